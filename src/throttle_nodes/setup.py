"""ament_python package: the graph's rclpy nodes (console scripts in lib/throttle_nodes)."""
from setuptools import find_packages, setup

PACKAGE = "throttle_nodes"
NODES = {
    "engine_plant": "engine_plant",
    "sensor_filters": "sensor_filters",
    "speed_reference": "speed_reference",
    "speed_surface": "speed_surface",
    "manifold_surface": "manifold_surface",
    "adaptation": "adaptation",
    "recorder": "recorder",
}

setup(
    name=PACKAGE,
    version="0.1.0",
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
    entry_points={"console_scripts": [
        f"{exe} = {PACKAGE}.{module}:main" for exe, module in NODES.items()]},
)
