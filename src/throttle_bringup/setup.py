"""ament_python package: launch files, the plain-Python runner, fault and paper campaigns."""

from setuptools import find_packages, setup

PACKAGE = "throttle_bringup"

setup(
    name=PACKAGE,
    version="0.2.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (
            f"share/{PACKAGE}/launch",
            ["launch/throttle_graph.launch.py", "launch/vehicles.launch.py"],
        ),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Throttle control maintainers",
    maintainer_email="maintainers@example.org",
    description="Bring-up of the sliding-mode throttle-control graph",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "run_graph = throttle_bringup.run:main",
            "faults = throttle_bringup.faults:main",
            "paper = throttle_bringup.paper:main",
        ]
    },
)
