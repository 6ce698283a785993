"""ament_python package: recorder, bag reading, analysis, figures, replay and re-run."""

import sys
from pathlib import Path

from setuptools import find_packages, setup

try:
    from throttle_core.registry import NODES
except ImportError:  # building from the source tree without an install
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "throttle_core"))
    from throttle_core.registry import NODES

PACKAGE = "throttle_bags"

setup(
    name=PACKAGE,
    version="0.2.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Throttle control maintainers",
    maintainer_email="maintainers@example.org",
    description="Bags of the throttle-control graph: recorder, analysis, figures, replay",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            *(spec.entry_point for spec in NODES.values() if spec.package == PACKAGE),
            "play = throttle_bags.play:main",
            "rerun = throttle_bags.rerun:main",
            "offline_bag = throttle_bags.offline_bag:main",
        ]
    },
)
