"""ament_python package: the pure numerical core (no rclpy)."""
from setuptools import find_packages, setup

PACKAGE = "throttle_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy", "PyYAML"],
    zip_safe=True,
    maintainer="Throttle control maintainers",
    maintainer_email="maintainers@example.org",
    description="Sliding-mode throttle control core (Choi and Hedrick 1996), numpy only",
    license="Apache-2.0",
    tests_require=["pytest"],
)
