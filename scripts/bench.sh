#!/usr/bin/env bash
# Run every benchmark in bench/ (each prints a table and writes bench/results/*.json).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=/dev/null
set +u; source "$ROOT/env.sh"; set -u
cd "$ROOT"
for b in bench/bench_*.py; do
  echo "== $b"
  python "$b"
done
