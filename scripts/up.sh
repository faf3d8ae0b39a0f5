#!/usr/bin/env bash
# The suite in the foreground until Ctrl-C, on ROS_DOMAIN_ID (default 0),
# recording to runs/<UTC time>/. Call it from another shell after `source env.sh`.
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=/dev/null
source "$ROOT/env.sh"
cd "$ROOT"
echo "[up] ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}"
exec python -m coop_bringup.up "$@"
