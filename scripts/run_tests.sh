#!/usr/bin/env bash
# Run every test: each package's tests through colcon test, then the system
# tests in tests/ (real nodes on a private ROS domain). Exits non-zero on any
# failure; prints the runners' own summary lines.
set -o pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=/dev/null
source "$ROOT/env.sh"
# a private ROS domain per run, so that parallel runs on one machine do not meet; within
# 1-100: DDS derives its UDP ports from the domain, and above 101 they fall in Linux's
# ephemeral range (32768-60999), where any outgoing socket can take one (ROS 2 docs,
# "About Domain ID": choose 0-101)
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 1 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
status=0

echo "== colcon test (package tests) on ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
cd "$ROOT/ros2_ws"
colcon --log-base log test --event-handlers console_direct+ \
  --pytest-args -q -p no:cacheprovider || status=1
colcon --log-base log test-result --verbose || status=1

echo "== system tests (tests/)"
cd "$ROOT"
python -m pytest -q -p no:cacheprovider tests
rc=$?
if [ $rc -ne 0 ]; then status=1; fi

[ $status -eq 0 ] || echo "make test: FAILED (see the failures above)" >&2
exit $status
