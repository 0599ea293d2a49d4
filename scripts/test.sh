#!/usr/bin/env bash
# Set up the venv (test requirements) and run the whole test suite, lint included.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup_venv.sh requirements-test.txt
# shellcheck source=/dev/null
. scripts/env.sh
# One DDS domain per test run so that parallel runs never see each other.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 100 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export MPLBACKEND=Agg
exec python -m pytest "$@"
