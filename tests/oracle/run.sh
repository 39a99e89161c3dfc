#!/usr/bin/env bash
# Pinocchio oracle for `tauforge eval`: see README.md beside this file.
# Usage: tests/oracle/run.sh [oracle.py options, e.g. --robot solo12 --samples 5]
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="$HERE/.venv"
REQS="$HERE/requirements.txt"
STAMP="$VENV/.oracle-requirements"
PYTHON="${PYTHON:-python3}"

if [ ! -x "$VENV/bin/python" ]; then
    echo "oracle: creating $VENV" >&2
    if ! "$PYTHON" -m venv "$VENV"; then
        echo "oracle: '$PYTHON -m venv' failed (on Debian/Ubuntu: apt-get install python3-venv)" >&2
        rm -rf "$VENV"
        exit 1
    fi
fi
# Reinstall only when requirements.txt changed since the last good install.
if ! cmp -s "$REQS" "$STAMP"; then
    echo "oracle: installing $(grep -v '^#' "$REQS" | tr '\n' ' ')" >&2
    "$VENV/bin/python" -m pip install --disable-pip-version-check -q -r "$REQS"
    cp "$REQS" "$STAMP"
fi

# --robots-dir: only set up the venv and print example-robot-data's robots
# directory (for configs that name ${EXAMPLE_ROBOT_DATA}/...).
if [ "${1:-}" = "--robots-dir" ]; then
    exec "$VENV/bin/python" -c 'import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).parent.parent / "cmeel.prefix/share/example-robot-data/robots")'
fi

# --controller FILE.json ...: SciPy CARE and Pinocchio Φ0/B checks of a
# controller.json (tests/oracle/controller.py); needs no tauforge binary.
if [ "${1:-}" = "--controller" ]; then
    shift
    exec "$VENV/bin/python" "$HERE/controller.py" "$@"
fi

# --self-check needs no tauforge binary.
case " $* " in
    *" --self-check "*) exec "$VENV/bin/python" "$HERE/oracle.py" "$@" ;;
esac

(cd "$ROOT" && cargo build --release -p tauforge-cli)
TARGET_DIR="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET_DIR" in /*) ;; *) TARGET_DIR="$ROOT/$TARGET_DIR" ;; esac

exec "$VENV/bin/python" "$HERE/oracle.py" --tauforge "$TARGET_DIR/release/tauforge" "$@"
