"""The launch file under launch_testing, as on a stock ROS 2 Jazzy install (skipped without it).

``ros2 launch throttle_bringup throttle_graph.launch.py`` with a 2 s lock-step
scenario: the plant reports the run complete, and the launch ends by itself
with every process exiting 0 (the bag closed).  Run by pytest with jazzy's
``launch_testing`` plugin, or by ``launch_test tests/test_launch.py``.
"""

import os
import tempfile
import unittest

import pytest

pytest.importorskip("launch_testing")
ament_index = pytest.importorskip("ament_index_python.packages")

import launch  # noqa: E402
import launch_testing.actions  # noqa: E402
import launch_testing.asserts  # noqa: E402
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402

BAG = os.path.join(tempfile.mkdtemp(prefix="launch_test_"), "bag")


@pytest.mark.launch_test
def generate_test_description():
    """The graph's launch file, 2 s of Fig. 9 in lock-step, into a fresh bag folder."""
    share = ament_index.get_package_share_directory("throttle_bringup")
    graph = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(os.path.join(share, "launch", "throttle_graph.launch.py")),
        launch_arguments={
            "scenario": "fig09_experiment_1hz",
            "duration_s": "2.0",
            "bag": BAG,
        }.items(),
    )
    return launch.LaunchDescription([graph, launch_testing.actions.ReadyToTest()])


class TestGraphRuns(unittest.TestCase):
    """While the launch runs."""

    def test_the_plant_completes_the_run(self, proc_output):
        """2 s / 12 ms = 167 samples, then the plant's "run complete" line."""
        proc_output.assertWaitFor("run complete: 167 samples", timeout=180, stream="stderr")


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):
    """After the launch ended by itself."""

    def test_every_process_exited_cleanly(self, proc_info):
        """Exit 0 everywhere: nothing crashed on the way out."""
        launch_testing.asserts.assertExitCodes(proc_info, allowable_exit_codes=[0])

    def test_the_bag_is_closed(self):
        """rosbag2's layout: one metadata.yaml for the run's folder."""
        self.assertTrue(os.path.isfile(os.path.join(BAG, "metadata.yaml")))
