#!/usr/bin/env python3
"""Paste the last outputs of the measuring commands into the README, whole, between its markers.

Each ``<!-- name -->`` ... ``<!-- /name -->`` block of ``README.md`` is
replaced by the file the command of that name last wrote (under
``results/``); a block whose file does not exist is left as it is, and named
on stderr.  No number in those blocks is typed by hand.

| marker | written by |
|---|---|
| make-run | ``make run`` (``results/make-run.txt``) |
| teststand-report | ``python -m throttle_core.teststand`` (``results/teststand.txt``) |
| paper-claims | ``make figures`` (``results/paper/report.md``, its claim-by-claim part) |
| robustness | ``make robustness`` (``results/robustness/robustness.md``) |
| fast-sine | ``make fast-sine`` (``results/fast_sine/fast_sine.md``) |
| faults | ``make faults`` (``results/faults/faults.md``) |
| attacks | ``make attacks`` (``results/attacks/attacks.md``) |
| timing | ``make timing`` (``results/timing/timing.md``) |
| timing-idle | ``make timing-idle`` (``results/timing_idle/timing.md``) |
| timing-long | ``make timing-long`` (``results/timing_10min/timing.md``) |
| timing-background | ``make timing-background`` (``results/timing_background/timing.md``) |
| timing-ipc | ``make timing-ipc`` (``results/timing_ipc/timing.md``) |
| join-stall | ``make join-stall`` (``results/join_stall/join_stall.md``) |
| join-stall-off | ``make join-stall`` (``results/join_stall_off/join_stall.md``) |
| benchmarks | ``make benchmark`` (``results/benchmarks/benchmarks.md``) |
| wire | ``make benchmark`` (``results/wire/wire.md``, ``benchmarks/wire.py``) |
| heap-reserve | ``make heap-reserve`` (``results/heap_reserve/heap_reserve.md``) |
| start-stop | ``python tools/start_stop.py --out results/start_stop.txt`` (a ROS install) |

Usage: ``python tools/update_readme.py`` (``make readme``).
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


def _code(text: str) -> str:
    return "\n".join("    " + line if line else "" for line in text.rstrip("\n").splitlines())


def _claims(text: str) -> str:
    return text.partition("## Claim by claim")[2].strip()


def _benchmarks(text: str) -> str:
    # below the README's own heading: the file's title goes, its sections become sub-sections
    body = text.split("\n", 1)[1] if text.startswith("# ") else text
    return body.replace("\n## ", "\n#### ").strip()


SOURCES = {
    "make-run": (RESULTS / "make-run.txt", _code),
    "teststand-report": (RESULTS / "teststand.txt", _code),
    "paper-claims": (RESULTS / "paper" / "report.md", _claims),
    "robustness": (RESULTS / "robustness" / "robustness.md", str.strip),
    "fast-sine": (RESULTS / "fast_sine" / "fast_sine.md", str.strip),
    "faults": (RESULTS / "faults" / "faults.md", str.strip),
    "attacks": (RESULTS / "attacks" / "attacks.md", str.strip),
    "timing": (RESULTS / "timing" / "timing.md", str.strip),
    "timing-idle": (RESULTS / "timing_idle" / "timing.md", str.strip),
    "timing-long": (RESULTS / "timing_10min" / "timing.md", str.strip),
    "timing-background": (RESULTS / "timing_background" / "timing.md", str.strip),
    "timing-ipc": (RESULTS / "timing_ipc" / "timing.md", str.strip),
    "join-stall": (RESULTS / "join_stall" / "join_stall.md", str.strip),
    "join-stall-off": (RESULTS / "join_stall_off" / "join_stall.md", str.strip),
    "benchmarks": (RESULTS / "benchmarks" / "benchmarks.md", _benchmarks),
    "wire": (RESULTS / "wire" / "wire.md", str.strip),
    "heap-reserve": (RESULTS / "heap_reserve" / "heap_reserve.md", str.strip),
    "start-stop": (RESULTS / "start_stop.txt", _code),
}


def update(readme: Path = ROOT / "README.md") -> list[str]:
    """Replace every block whose source exists; return the names of those left as they were."""
    text = readme.read_text()
    missing = []
    for name, (path, shape) in SOURCES.items():
        tag = re.escape(name)
        pattern = re.compile(rf"(<!-- {tag} -->\n)(.*?)(<!-- /{tag} -->)", re.S)
        if not pattern.search(text):
            continue
        if not path.is_file():
            missing.append(name)
            continue
        body = shape(path.read_text())
        text = pattern.sub(lambda m, b=body: m.group(1) + b + "\n" + m.group(3), text)
    readme.write_text(text)
    return missing


def main() -> int:
    """Update the README; say which blocks had no output to take."""
    for name in update():
        print(
            f"{name}: no output yet ({SOURCES[name][0].relative_to(ROOT)}); left as it was",
            file=sys.stderr,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
