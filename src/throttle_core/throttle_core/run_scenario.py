"""Run scenarios through the offline simulator and print their tracking-error table.

``python -m throttle_core.run_scenario SCENARIO [SCENARIO ...] [--pi]``: each
scenario is a name from ``config/scenarios`` or a path.  With ``--pi`` the PI
baseline runs the same scenario beside the sliding controller.
"""

from __future__ import annotations

import argparse
import sys
import time

from .metrics import tracking_error
from .parameters import ParameterError
from .report import table
from .config import load_scenario
from .maps import MapError
from .simulator import simulate

COLUMNS = [
    ("scenario", "scenario"),
    ("controller", "controller"),
    ("rms_rpm", "RMS [rpm]"),
    ("peak_rpm", "peak [rpm]"),
    ("mean_rpm", "mean [rpm]"),
    ("speedup", "x real time"),
]


def run(name: str, controller: str) -> dict:
    """One offline run: its tracking error and speed."""
    scenario = load_scenario(name)
    start = time.perf_counter()
    out = simulate(scenario, controller=controller)
    elapsed = time.perf_counter() - start
    err = tracking_error(out.t, out.speed, out.speed_des, scenario.settle_time)
    return {
        "scenario": scenario.name,
        "controller": controller,
        "speedup": scenario.duration / elapsed,
        **{k: float(v) for k, v in err.items()},
    }


def main(argv=None) -> int:
    """Command line: scenarios -> error table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="+")
    parser.add_argument("--pi", action="store_true", help="also run the PI baseline")
    args = parser.parse_args(argv)
    rows = []
    try:
        for name in args.scenarios:
            rows.append(run(name, "sliding"))
            if args.pi:
                rows.append(run(name, "pi"))
    except (ParameterError, FileNotFoundError, MapError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(
        "Tracking error of the true speed after each scenario's settling time (offline simulator)"
    )
    print(table(rows, COLUMNS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
