"""ament_python package: bag reading, metrics, figures and replay (rosbags, no rosbag2 needed)."""
from setuptools import find_packages, setup

PACKAGE = "throttle_bags"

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
    description="Bags of the throttle-control graph: analysis, figures, replay",
    license="Apache-2.0",
)
