"""Two vehicles in one stack and one domain: the graph twice, under /car1 and /car2.

``ros2 launch throttle_bringup vehicles.launch.py [lockstep:=true] [scenario:=...]``

Each vehicle is the full graph (plant standing for its engine, controllers,
recorder) under its own namespace.  In lock-step each vehicle's plant
publishes its own clock (``/car1/clock``, ``/car2/clock``): every node of a
vehicle has ``/clock`` remapped to it, so each vehicle runs on its own sim
time, which a ROS user reads per vehicle, and neither waits for the other.  In
real time there is no clock topic and the namespaces keep them apart.  Each
vehicle records its own bag.
"""

import time

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare

VEHICLES = ("car1", "car2")


def generate_launch_description():
    """Both vehicles."""
    graph = PathJoinSubstitution(
        [FindPackageShare("throttle_bringup"), "launch", "throttle_graph.launch.py"]
    )
    arguments = [
        DeclareLaunchArgument(
            "lockstep",
            default_value="true",
            description="lock-step (per-vehicle sim time) or real time",
        ),
        DeclareLaunchArgument(
            "scenario", default_value="", description="the scenario both vehicles run"
        ),
    ]
    stamp = time.strftime("%Y%m%d_%H%M%S")
    for name in VEHICLES:
        arguments.append(
            IncludeLaunchDescription(
                PythonLaunchDescriptionSource(graph),
                launch_arguments={
                    "namespace": f"/{name}",
                    "clock_topic": f"/{name}/clock",
                    "lockstep": LaunchConfiguration("lockstep"),
                    "scenario": LaunchConfiguration("scenario"),
                    "bag": f"{name}_{stamp}",
                }.items(),
            )
        )
    return LaunchDescription(arguments)
