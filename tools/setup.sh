#!/usr/bin/env bash
# Set up the workspace on a fresh machine, fast and idempotent on a second run:
#   1. a venv (.venv) with the pinned requirements (skipped when requirements.txt is unchanged),
#   2. the fix for build-machine paths in the ROS 2 wheels' CMake files,
#   3. a colcon build of ros2_ws (skipped when no source file changed),
#   4. the compiled MiniLM encoder in the cache folder (skipped when it is there).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
python="${PYTHON:-python3.11}"
command -v "$python" >/dev/null || python=python3

# A full ROS 2 Jazzy install (e.g. the official Docker image) provides rclpy and the build
# tools; the venv then sees its packages and only adds the Python dependencies.
system_ros=/opt/ros/jazzy/setup.bash
if [ -f "$system_ros" ]; then
  set +u; . "$system_ros"; set -u
  python=python3
  venv_flags=(--system-site-packages)
  requirements=requirements/python.txt
else
  venv_flags=()
  requirements=requirements.txt
fi
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $($python --version)"
  "$python" -m venv "${venv_flags[@]}" .venv
fi
# shellcheck disable=SC1091
. .venv/bin/activate
stamp=.venv/.requirements.sha256
want="$(cat requirements.txt requirements/*.txt | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  echo "setup: installing pinned requirements ($requirements)"
  pip install --disable-pip-version-check -q -r "$requirements"
  # Packages whose declared deps would pull a second cv2 (see the file's comment).
  pip install --disable-pip-version-check -q --no-deps -r requirements/no_deps.txt
  if [ ! -f "$system_ros" ]; then python tools/fix_ros_wheel_paths.py; fi
  echo "$want" > "$stamp"
else
  echo "setup: requirements up to date"
fi

if [ ! -f "$system_ros" ]; then
  export AMENT_PREFIX_PATH="$VIRTUAL_ENV" CMAKE_PREFIX_PATH="$VIRTUAL_ENV"
fi
build_stamp=ros2_ws/install/.sources.sha256
sources="$(find ros2_ws/src -type f \( -name '*.msg' -o -name '*.srv' -o -name '*.action' \
  -o -name 'CMakeLists.txt' -o -name 'package.xml' -o -name 'setup.py' -o -name 'setup.cfg' -o -path '*/config/*' -o -path '*/launch/*' \
  -o -path '*/resource/*' \) -not -path '*/__pycache__/*' \
  -print0 | sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$build_stamp" 2>/dev/null || true)" != "$sources" ]; then
  echo "setup: colcon build of ros2_ws"
  (cd ros2_ws && colcon --log-base log build --symlink-install \
     --event-handlers console_cohesion- summary+ \
     --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VIRTUAL_ENV/bin/python" \
     2>&1 | grep -v "doesn't contain any 'local_setup" | tail -n 20)
  test -f ros2_ws/install/local_setup.bash
  echo "$sources" > "$build_stamp"
else
  echo "setup: ros2_ws build up to date (python sources are symlinked)"
fi

# The shared MiniLM encoder, compiled once (core/minilm.py), so that no process of the graph
# imports transformers at start-up; a no-op (about a second) when it is already there.
# shellcheck disable=SC1091
(set +u; . ./env.sh && python -m lang2ltl2_grounding.core.minilm) \
  || echo "setup: could not compile MiniLM now; the first process that needs it will" >&2
