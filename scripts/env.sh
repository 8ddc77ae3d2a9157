# Source this file (bash) to use the built workspace: venv + ROS 2 Jazzy environment + ptz-network.
#   source scripts/env.sh
_ptz_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export VIRTUAL_ENV="$_ptz_root/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# colcon's setup.bash chains nothing here (the venv is not a colcon prefix), so it only adds our packages.
# colcon's scripts read unset variables: allow that while sourcing, even under `set -u`.
case $- in *u*) _ptz_nounset=1; set +u ;; *) _ptz_nounset=0 ;; esac
# shellcheck disable=SC1091
source "$_ptz_root/ros2_ws/install/setup.bash"
[ "$_ptz_nounset" = 1 ] && set -u
unset _ptz_nounset
# the packages' executables (console_scripts, installed where `ros2 run` would look) by name,
# e.g. `ptz_eval --list-policies`, `pss_score`, `world_node`
for _ptz_bin in "$_ptz_root"/ros2_ws/install/*/lib/*/; do
  case "$_ptz_bin" in */python3*/) continue ;; esac
  case ":$PATH:" in *":${_ptz_bin%/}:"*) ;; *) PATH="${_ptz_bin%/}:$PATH" ;; esac
done
unset _ptz_bin
export PATH
export PTZ_ROOT="$_ptz_root"
unset _ptz_root
