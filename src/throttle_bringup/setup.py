"""ament_python package: launch file, configuration and the plain-Python graph runner."""
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "throttle_bringup"
HERE = Path(__file__).resolve().parent


def tree(folder):
    """data_files entries installing ``folder`` (here a link to the workspace config/) to share/."""
    entries = {}
    for path in sorted((HERE / folder).rglob("*")):
        if path.is_file():
            rel = path.relative_to(HERE)
            entries.setdefault(f"share/{PACKAGE}/{rel.parent}", []).append(str(rel))
    return list(entries.items())


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", ["launch/throttle_graph.launch.py"]),
        *tree("config"),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Throttle control maintainers",
    maintainer_email="maintainers@example.org",
    description="Bring-up of the sliding-mode throttle-control graph",
    license="Apache-2.0",
    entry_points={"console_scripts": ["run_graph = throttle_bringup.run:main"]},
)
