"""ament_python package: the pure numerical core (no rclpy), and the configuration it reads."""

from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "throttle_core"
HERE = Path(__file__).resolve().parent


def tree(folder):
    """data_files entries installing ``folder`` (a link to the workspace config/) to share/."""
    entries = {}
    for path in sorted((HERE / folder).rglob("*")):
        if path.is_file():
            rel = path.relative_to(HERE)
            entries.setdefault(f"share/{PACKAGE}/{rel.parent}", []).append(str(rel))
    return list(entries.items())


setup(
    name=PACKAGE,
    version="0.2.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        *tree("config"),
    ],
    install_requires=["setuptools", "numpy", "PyYAML"],
    zip_safe=True,
    maintainer="Throttle control maintainers",
    maintainer_email="maintainers@example.org",
    description="Sliding-mode throttle control core (Choi and Hedrick 1996), numpy only",
    license="Apache-2.0",
    entry_points={"console_scripts": ["simulate = throttle_core.run_scenario:main"]},
)
