# Source me: the environment the PyPI ROS wheels need (they do not set AMENT_PREFIX_PATH).
_ipmc_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_ipmc_venv="${IPMC_VENV:-$_ipmc_root/.venv}"
export VIRTUAL_ENV="$_ipmc_venv"
export PATH="$_ipmc_venv/bin:$PATH"
export AMENT_PREFIX_PATH="$_ipmc_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
