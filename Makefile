# The two commands of the README: `make run` and `make test`.  Each sets up what it needs on a
# fresh machine (a virtual environment in .venv with the pinned requirements, a colcon build of
# src/ into install/) and skips the set-up when nothing changed.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
SCENARIO ?= fig11_experiment_3hz
# The venv and the colcon install, as `source install/setup.bash` would give.
WITH_ENV := . $(VENV)/bin/activate && . install/setup.sh &&
SOURCES := $(shell find src -name '*.py' -o -name 'package.xml' -o -name 'setup.cfg' 2>/dev/null) \
           $(shell find config -type f 2>/dev/null)

.PHONY: run test simulate figures faults attacks benchmark timing timing-idle timing-long timing-background timing-ipc join-stall heap-reserve robustness fast-sine calibrate montecarlo readme lint defaults clean

$(VENV)/.installed: requirements.txt requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $@

install/.built: $(VENV)/.installed $(SOURCES)
	. $(VENV)/bin/activate && colcon --log-base build/log build --base-paths src \
	    --build-base build --install-base install --event-handlers console_cohesion- console_stderr- summary-
	touch $@

export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

## The default scenario through the real node graph (lock-step, its own DDS domain), recorded to
## a bag under bags/, then its error table, metrics.json and figure computed from the bag.
## What it prints is also kept in results/make-run.txt (the README's quick start shows it).
run: install/.built
	mkdir -p results
	set -o pipefail; $(WITH_ENV) python -m throttle_bringup.run $(SCENARIO) | tee results/make-run.txt

## The test suite.
test: install/.built
	$(WITH_ENV) python -m pytest -q tests

## The same scenario through the offline simulator (no ROS), with the PI baseline beside it.
simulate: install/.built
	$(WITH_ENV) python -m throttle_core.run_scenario $(SCENARIO) --pi

## The paper's fourteen figures and report.md through the graph, into results/paper.
## Also the test-stand engine's model-error report, results/teststand.txt.
figures: install/.built
	mkdir -p results
	$(WITH_ENV) python -m throttle_core.teststand > results/teststand.txt
	$(WITH_ENV) python -m throttle_bringup.paper --out results/paper

## The fault campaign, both groupings, into results/faults (the README's table).
faults: install/.built
	$(WITH_ENV) python -m throttle_bringup.faults --grouping isolated control \
	    --markdown results/faults/faults.md --json results/faults/faults.json --out results/faults/runs

## The attack campaign, into results/attacks (the README's table).
attacks: install/.built
	$(WITH_ENV) python -m throttle_bringup.attacks --markdown results/attacks/attacks.md \
	    --json results/attacks/attacks.json

## rclpy's take of an 8 MB request with and without the realtime option's heap reserve.
heap-reserve: install/.built
	$(WITH_ENV) python benchmarks/heap_reserve.py --out results/heap_reserve

## Accuracy of every controller, the graph's timing, offline speed (results/benchmarks).
benchmark: install/.built
	$(WITH_ENV) python benchmarks/run_all.py
	$(WITH_ENV) python benchmarks/wire.py

## The timing matrix: groupings x realtime option x load, 60 s each (results/timing).
timing: install/.built
	$(WITH_ENV) python benchmarks/graph_timing.py

## The composed groupings with the realtime option, idle and with the CPUs kept from halting
## (SCHED_IDLE pollers), three runs each (results/timing_idle).
timing-idle: install/.built
	$(WITH_ENV) python benchmarks/graph_timing.py --seconds 30 --groupings control,single \
	    --realtime on --load idle,poll --repeats 3 --no-lockstep --out results/timing_idle

## Ten minutes in real time, idle, no realtime option: the default grouping, then the single one
## (results/timing_10min).
timing-long: install/.built
	$(WITH_ENV) python benchmarks/graph_timing.py --seconds 600 --groupings control,single \
	    --realtime off --load idle --no-lockstep --out results/timing_10min

## The default real-time graph against the same with the recorder and the lifecycle manager in
## the background (config/modes/background.yaml), alternating, idle and busy
## (results/timing_background).
timing-background: install/.built
	$(WITH_ENV) python benchmarks/graph_timing.py --seconds 30 --groupings control \
	    --realtime off,background --load idle,busy --repeats 3 --no-lockstep \
	    --out results/timing_background

## The control container with its bus and without (use_intra_process_comms off), alternating,
## real time idle and busy, and lock-step (results/timing_ipc).
timing-ipc: install/.built
	$(WITH_ENV) python benchmarks/graph_timing.py --seconds 20 --groupings control \
	    --realtime off --load idle,busy --ipc on,off --repeats 3 --out results/timing_ipc

## Processes joining the domain of a real-time run, beside two busy loops (results/join_stall).
join-stall: install/.built
	$(WITH_ENV) python benchmarks/join_stall.py --runs 12 --kinds subscriber --transports shm,udp
	$(WITH_ENV) python benchmarks/join_stall.py --runs 8 --kinds subscriber --transports shm,udp \
	    --realtime off --out results/join_stall_off

## The robustness map: model error x frequency x controller on the test stand (results/robustness).
robustness: install/.built
	$(WITH_ENV) python benchmarks/robustness.py

## What stops the robust mode at 5 Hz +/-50 rpm: the speed's gain, the plate's slew (results/fast_sine).
fast-sine: install/.built
	$(WITH_ENV) python benchmarks/fast_sine.py

## Calibrate the advance and the fair PI on the test-stand engine (writes scenarios/base/teststand.yaml).
calibrate: install/.built
	$(WITH_ENV) python tools/calibrate_teststand.py all --write

## 10,000 draws of plant truth (results/montecarlo).
montecarlo: install/.built
	$(WITH_ENV) python benchmarks/montecarlo.py

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .

## Paste the last outputs of the commands above into the README (tools/update_readme.py).
readme: $(VENV)/.installed
	$(PY) tools/update_readme.py

## Regenerate config/defaults.yaml from the schemas.
defaults: $(VENV)/.installed
	$(PY) tools/generate_defaults.py

clean:
	rm -rf build install log
