# Source me: `source env.sh` puts the project's venv, the built ROS 2 overlay and the
# loopback-only network settings into this shell. After it, `ros2 ...` and `lang2ltl2 ...` work.
# Run `make setup` (or any make target) first on a fresh machine.

LANG2LTL2_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
export LANG2LTL2_ROOT

if [ ! -x "$LANG2LTL2_ROOT/.venv/bin/python" ]; then
  echo "env.sh: no virtual environment at $LANG2LTL2_ROOT/.venv; run 'make setup' first." >&2
  return 1 2>/dev/null || exit 1
fi

# A full ROS 2 Jazzy install, when present, comes first (its rclpy, its ros2 command).
if [ -f /opt/ros/jazzy/setup.bash ] && [ -z "${ROS_DISTRO:-}" ]; then
  # shellcheck disable=SC1091
  . /opt/ros/jazzy/setup.bash
fi

# A real ROS install's ros2 wins; remember whether one was on PATH before the venv.
if [ -z "${LANG2LTL2_REAL_ROS2+x}" ]; then
  LANG2LTL2_REAL_ROS2="$(command -v ros2 2>/dev/null || true)"
  export LANG2LTL2_REAL_ROS2
fi

# shellcheck disable=SC1091
. "$LANG2LTL2_ROOT/.venv/bin/activate"
if [ -z "${ROS_DISTRO:-}" ]; then
  # ROS 2 from the venv's wheels: the venv is the underlay.
  export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
fi
if [ -f "$LANG2LTL2_ROOT/ros2_ws/install/local_setup.bash" ]; then
  # shellcheck disable=SC1091
  . "$LANG2LTL2_ROOT/ros2_ws/install/local_setup.bash"
fi
export PATH="$LANG2LTL2_ROOT/tools/bin:$PATH"
if [ -z "$LANG2LTL2_REAL_ROS2" ]; then
  # No real ROS 2 install: our ros2 command (tools/ros2_cli) with ros2cli's syntax.
  export PATH="$LANG2LTL2_ROOT/tools/ros2_cli/bin:$PATH"
fi

# The network rule: ROS 2 stays on loopback. Unless ROS_DOMAIN_ID is given, every shell of
# this checkout shares one domain id (derived from the checkout's path), so `make up` in one
# shell and `ros2 service call` in another meet, while another checkout (CI's clone, say) gets
# its own. Test runs and `make demo` pick a domain of their own on top of this.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export FASTRTPS_DEFAULT_PROFILES_FILE="$LANG2LTL2_ROOT/config/fastdds_loopback.xml"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  ROS_DOMAIN_ID=$(( ($(printf '%s' "$LANG2LTL2_ROOT" | cksum | cut -d' ' -f1) % 100) + 1 ))
  export ROS_DOMAIN_ID
fi
# Models ship in registry packages; nothing may be fetched at run time.
export HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1
# No "Loading weights" progress bar on every model load (nodes' logs, the CLI's stderr).
export HF_HUB_DISABLE_PROGRESS_BARS=1
