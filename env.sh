# Source this file for a shell with coop ready: rclpy, the built interfaces
# (coop_msgs), the nodes on PATH and the configuration directory.
#   source env.sh
# Run scripts/setup.sh (or any make target) once first.
_coop_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -x "$_coop_root/.venv/bin/python" ]; then
  echo "coop: $_coop_root/.venv is missing: run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
if [ -f /opt/ros/jazzy/setup.bash ]; then
  # shellcheck source=/dev/null
  source /opt/ros/jazzy/setup.bash
fi
# shellcheck source=/dev/null
VIRTUAL_ENV_DISABLE_PROMPT=1 source "$_coop_root/.venv/bin/activate"
if [ ! -f /opt/ros/jazzy/setup.bash ]; then
  # ROS from the wheels: the venv prefix is the ROS prefix.
  export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
fi
export COOP_ROOT="$_coop_root"
export COOP_CONFIG_DIR="${COOP_CONFIG_DIR:-$_coop_root/config}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
if [ "${1:-}" != "--no-workspace" ] && [ -f "$_coop_root/ros2_ws/install/setup.bash" ]; then
  # shellcheck source=/dev/null
  source "$_coop_root/ros2_ws/install/setup.bash"
fi
unset _coop_root
