#!/usr/bin/env bash
# Set up the venv (test requirements) and run the whole test suite, lint included.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup_venv.sh requirements-test.txt
# shellcheck source=/dev/null
. scripts/env.sh
# DDS domains of their own: the run's base (random in 100-199, so that parallel runs keep
# apart), then each DDS test the next of 30 (test/ros_fixtures.py), so that what one test
# leaves in the graph never meets the next one's nodes.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 100 ))}"
export IPMC_TEST_DOMAIN_SPAN="${IPMC_TEST_DOMAIN_SPAN:-30}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export MPLBACKEND=Agg
exec python -m pytest "$@"
