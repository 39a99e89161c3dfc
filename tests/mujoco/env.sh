#!/usr/bin/env bash
# MuJoCo for the `mujoco` feature of tauforge-sim (docs/mujoco.md): the
# libmujoco.so.3.17.0 that the PyPI wheel mujoco==3.17.0 ships (installed in
# the oracle venv from tests/oracle/requirements.txt), behind a folder with
# `libmujoco.so` -> that file, as mujoco-rs 7.0.0's build script wants
# (MUJOCO_DYNAMIC_LINK_DIR at build time, LD_LIBRARY_PATH at run time).
#
# Usage: eval "$(bash tests/mujoco/env.sh)"
# Prints the two `export` lines; everything else goes to stderr.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="$ROOT/tests/oracle/.venv"

# Creates the venv and installs requirements.txt (mujoco included) if needed.
bash "$ROOT/tests/oracle/run.sh" --robots-dir >/dev/null

PKG="$("$VENV/bin/python" -c 'import mujoco, os; assert mujoco.__version__ == "3.17.0", mujoco.__version__; print(os.path.dirname(mujoco.__file__))')"
LIB="$PKG/libmujoco.so.3.17.0"
if [ ! -f "$LIB" ]; then
    echo "mujoco: $LIB not found (is mujoco==3.17.0 installed in $VENV?)" >&2
    exit 1
fi
TARGET_DIR="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET_DIR" in /*) ;; *) TARGET_DIR="$ROOT/$TARGET_DIR" ;; esac
DIR="$TARGET_DIR/mujoco-lib"
mkdir -p "$DIR"
ln -sfn "$LIB" "$DIR/libmujoco.so"
ln -sfn "$LIB" "$DIR/libmujoco.so.3.17.0"
echo "export MUJOCO_DYNAMIC_LINK_DIR='$DIR'"
echo "export LD_LIBRARY_PATH='$DIR'\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
