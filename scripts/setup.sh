#!/usr/bin/env bash
# One-command set-up of ptz-network: venv with pinned requirements, CMake path repair, colcon build.
# Idempotent: each step is skipped when its inputs have not changed since it last succeeded.
# Usage: ./scripts/setup.sh [--force]   (PTZ_PYTHON=/path/to/python3.11 to choose the interpreter)
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
WS="$ROOT/ros2_ws"
STAMPS="$VENV/.ptz-stamps"
FORCE=0
[ "${1:-}" = "--force" ] && FORCE=1

# Serialise concurrent set-ups (two test runs, or a test run and a build) on one lock.
exec 9>"$ROOT/.setup.lock"
flock 9

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }
t0=$(date +%s)

# --- 1. Interpreter: the ROS 2 Jazzy wheels are cp311 only --------------------------------------
PY="${PTZ_PYTHON:-}"
if [ -z "$PY" ]; then
  for cand in python3.11 python3; do
    if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
      PY="$(command -v "$cand")"; break
    fi
  done
fi
[ -n "$PY" ] || die "Python 3.11 is required (the ros-jazzy-* wheels are cp311); none found as python3.11 or python3. Set PTZ_PYTHON=/path/to/python3.11."
"$PY" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || die "$PY is not Python 3.11."
command -v cmake >/dev/null || die "cmake is required to build ptz_msgs (apt-get install cmake)."
command -v c++ >/dev/null || command -v g++ >/dev/null || die "a C++ compiler is required to build ptz_msgs (apt-get install g++)."

# --- 2. venv + pinned requirements ------------------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
  say "creating venv $VENV with $PY"
  "$PY" -m venv "$VENV" || die "could not create the venv (is the python3.11 venv module installed?)"
fi
mkdir -p "$STAMPS"
req_hash=$(cat "$ROOT/requirements.txt" | sha256sum | cut -d' ' -f1)
if [ $FORCE = 1 ] || [ "$(cat "$STAMPS/requirements" 2>/dev/null)" != "$req_hash" ]; then
  say "installing pinned requirements (requirements.txt) into the venv"
  if ! "$VENV/bin/python" -m pip install --disable-pip-version-check -q -r "$ROOT/requirements.txt"; then
    if ! "$VENV/bin/python" -m pip download --no-deps -q -d "$(mktemp -d)" six==1.16.0 >/dev/null 2>&1; then
      die "pip could not reach the package registry (PyPI): check network/proxy settings, then re-run."
    fi
    die "pip install -r requirements.txt failed (see the pip output above)."
  fi
  echo "$req_hash" > "$STAMPS/requirements"
  rm -f "$STAMPS/cmake-paths"
else
  say "requirements up to date"
fi

# --- 3. Repair the wheels' CMake include paths (they name the build machine's dirs) -----------
py_inc=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
np_inc=$("$VENV/bin/python" -c 'import numpy; print(numpy.get_include())')
paths_key=$(printf '%s\n%s\n%s\n' "$req_hash" "$py_inc" "$np_inc" | sha256sum | cut -d' ' -f1)
if [ $FORCE = 1 ] || [ "$(cat "$STAMPS/cmake-paths" 2>/dev/null)" != "$paths_key" ]; then
  say "repairing CMake include paths -> $py_inc and $np_inc"
  "$VENV/bin/python" - "$VENV/share" "$py_inc" "$np_inc" <<'PYEOF'
import pathlib, re, sys
share, py_inc, np_inc = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3]
py_pat = re.compile(r"/opt/python/cp311-cp311/include/python3\.11")
np_pat = re.compile(r"/opt/python/cp311-cp311/lib/python3\.11/site-packages/numpy/(?:_core|core)/include")
n = 0
for f in share.rglob("*.cmake"):
    text = f.read_text(errors="surrogateescape")
    new = np_pat.sub(np_inc, py_pat.sub(py_inc, text))
    if new != text:
        f.write_text(new, errors="surrogateescape")
        n += 1
print(f"[setup] rewrote {n} CMake files")
PYEOF
  echo "$paths_key" > "$STAMPS/cmake-paths"
else
  say "CMake include paths already repaired"
fi

# --- 4. colcon build (skipped when no package manifest, build file or interface changed) ------
src_hash=$(cd "$WS/src" && find . -type f \( -name package.xml -o -name setup.py -o -name setup.cfg \
  -o -name CMakeLists.txt -o -name '*.msg' -o -name '*.srv' -o -name '*.action' -o -path '*/resource/*' \
  -o -path '*/config/*' -o -path '*/scenarios/*' \) -print0 | sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1)
build_key=$(printf '%s\n%s\n' "$paths_key" "$src_hash" | sha256sum | cut -d' ' -f1)
if [ $FORCE = 1 ] || [ "$(cat "$STAMPS/build" 2>/dev/null)" != "$build_key" ] || [ ! -f "$WS/install/setup.bash" ]; then
  say "colcon build (symlink install) in $WS"
  # a symlink install links each data file of the build tree to its source: one whose source was
  # moved or deleted (e.g. a config file that changed package) would stop the build
  [ -d "$WS/build" ] && find "$WS/build" "$WS/install" -xtype l -delete 2>/dev/null || true
  (
    cd "$WS"
    export PATH="$VENV/bin:$PATH" VIRTUAL_ENV="$VENV"
    export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV"
    "$VENV/bin/colcon" build --symlink-install --event-handlers console_direct- \
      --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF
  ) > "$STAMPS/colcon.log" 2>&1 || { tail -n 60 "$STAMPS/colcon.log" >&2; die "colcon build failed (full log: $STAMPS/colcon.log)."; }
  echo "$build_key" > "$STAMPS/build"
else
  say "workspace build up to date"
fi

say "done in $(( $(date +%s) - t0 )) s; use it with: source scripts/env.sh"
