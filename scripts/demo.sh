#!/usr/bin/env bash
# The main job: plan -> dynamics -> recording on the default scenario.
# The planner (issue 4/5) and the recorder (issue 6) are not built yet, so this
# only sets up and builds, and says so. It will never run a stand-in.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cat <<MSG
[demo] The workspace is set up and built (coop_msgs, coop_dynamics).
[demo] The main job needs the planning node and the recorder, which are not
[demo] built yet: nothing is planned or recorded. What works today:
[demo]   source env.sh && python -m coop_dynamics.node      # the dynamics node
[demo]   make test                                           # its physics and node tests
MSG
