# The two commands of the README: `make run` and `make test`.  Each sets up
# what it needs on a fresh machine (a virtual environment in .venv with the
# pinned requirements, a colcon build of src/ into install/) and skips the
# set-up when nothing changed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
SCENARIO ?= fig11_experiment_3hz
# The venv and the colcon install, as `source install/setup.bash` would give.
WITH_ENV := . $(VENV)/bin/activate && . install/setup.sh &&
SOURCES := $(shell find src -name '*.py' -o -name 'package.xml' -o -name 'setup.cfg' -o -name '*.launch.py' 2>/dev/null) \
           $(shell find config -type f 2>/dev/null)

.PHONY: run test simulate benchmark figures clean

$(VENV)/.installed: requirements.txt requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $@

install/.built: $(VENV)/.installed $(SOURCES)
	. $(VENV)/bin/activate && colcon --log-base build/log build --base-paths src \
	    --build-base build --install-base install --event-handlers console_cohesion- console_stderr- summary-
	touch $@

export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

## The default scenario through the real node graph (lock-step), recorded to a bag under
## bags/, then its error table, metrics.json and figure computed from the bag.
run: install/.built
	$(WITH_ENV) python -m throttle_bringup.run $(SCENARIO)

## The same scenario through the offline simulator (no ROS), with the PI baseline beside it.
simulate: install/.built
	$(WITH_ENV) python -m throttle_core.run_scenario $(SCENARIO) --pi

test: install/.built
	$(WITH_ENV) python -m pytest -q tests

clean:
	rm -rf build install log
