"""ament_python package: the graph's rclpy nodes (console scripts in lib/throttle_nodes).

The executables come from the registry of nodes (``throttle_core.registry``):
one per node of this package, plus ``throttle_container``, which hosts several.
"""

import sys
from pathlib import Path

from setuptools import find_packages, setup

try:
    from throttle_core.registry import NODES
except ImportError:  # building from the source tree without an install
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "throttle_core"))
    from throttle_core.registry import NODES

PACKAGE = "throttle_nodes"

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
    description="rclpy nodes of the sliding-mode throttle-control graph",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            *(spec.entry_point for spec in NODES.values() if spec.package == PACKAGE),
            "throttle_container = throttle_nodes.process:container_main",
        ]
    },
)
