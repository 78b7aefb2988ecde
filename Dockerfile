# Lang2LTL-2 on the official ROS 2 Jazzy image. Everything here is also runnable without
# Docker: the same `make setup` / `make demo` / `make test` work on a bare machine, where
# tools/setup.sh takes ROS 2 from the pinned PyPI wheels instead of /opt/ros/jazzy.
#   docker build -t lang2ltl2 .
#   docker run --rm -it lang2ltl2 make demo
FROM ros:jazzy-ros-base

RUN apt-get update \
 && apt-get install -y --no-install-recommends python3-venv python3-pip make \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /lang2ltl2
COPY . .
# With /opt/ros/jazzy present, setup makes a venv over the system ROS packages and installs
# only requirements/python.txt, then builds ros2_ws with colcon.
RUN bash tools/setup.sh

# env.sh sources /opt/ros/jazzy, the venv and the overlay, and applies the loopback-only
# network settings (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, the Fast DDS profile).
SHELL ["/bin/bash", "-c"]
CMD ["bash", "-c", "source env.sh && python tools/launch_graph.py"]
