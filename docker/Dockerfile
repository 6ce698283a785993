# The throttle-control graph on the official ROS 2 Jazzy image.
#   docker build -f docker/Dockerfile -t throttle-control .
#   docker run --rm -v "$PWD/bags:/ws/bags" -e THROTTLE_BAG_DIR=/ws/bags throttle-control
#   docker run --rm throttle-control ros2 launch throttle_bringup throttle_graph.launch.py \
#       scenario:=fig09_experiment_1hz lockstep:=false
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# Python packages that Ubuntu 24.04 does not ship at the pinned versions (rosbags and mcap are
# not packaged at all); the ROS packages themselves come from the base image.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3-pip python3-numpy python3-yaml \
       python3-matplotlib ros-jazzy-launch-ros ros-jazzy-lifecycle-msgs \
    && rm -rf /var/lib/apt/lists/*
RUN pip3 install --no-cache-dir --break-system-packages rosbags==0.11.9 mcap==1.6.0 tqdm==4.70.1

WORKDIR /ws
COPY src/ src/
COPY config/ config/
COPY colcon.meta .
RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --base-paths src --metas colcon.meta \
    && rm -rf build log

COPY docker/entrypoint.sh /entrypoint.sh
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "launch", "throttle_bringup", "throttle_graph.launch.py", "scenario:=fig11_experiment_3hz"]
