#!/usr/bin/env bash
# The main job: recorder + dynamics + planning nodes on a private ROS domain,
# three requests (or the one given: scenario [criterion]), a summary table,
# the recording in runs/<UTC time>/ and its report. Exit status non-zero on
# any failure, with the reason.
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=/dev/null
source "$ROOT/env.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 1 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
args=()
[ -n "${1:-}" ] && args+=(--scenario "$1")
[ -n "${2:-}" ] && args+=(--criterion "$2")
cd "$ROOT"
echo "[demo] ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
exec python -m coop_bringup.demo "${args[@]}"
