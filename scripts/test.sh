#!/usr/bin/env bash
# Run every test of ptz-network against the built workspace (sets it up first when needed).
# Usage: ./scripts/test.sh [pytest args...]     e.g. ./scripts/test.sh tests/core -k camera
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
cd "$ROOT"
echo "[test] pytest"
set +e
python -m pytest "$@"
rc=$?
echo "[test] ruff check"
ruff check --quiet .
lint=$?
echo "[test] mypy"
mypy
types=$?
set -e
if [ $rc -eq 5 ]; then echo "[test] ERROR: no tests were collected" >&2; exit 1; fi
if [ $rc -ne 0 ]; then echo "[test] FAILED: pytest exit code $rc" >&2; exit $rc; fi
if [ $lint -ne 0 ]; then echo "[test] FAILED: ruff found problems (above)" >&2; exit 1; fi
if [ $types -ne 0 ]; then echo "[test] FAILED: mypy found problems (above)" >&2; exit 1; fi
echo "[test] all passed"
