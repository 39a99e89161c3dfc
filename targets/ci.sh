#!/usr/bin/env bash
# Usage: bash targets/ci.sh
#
# Everything the board side needs, from a fresh machine: installs what is
# missing (QEMU from Debian, the Cortex-M target and llvm-tools via rustup),
# then for each firmware: the QEMU run (exit 0, ends with `done`), the
# board-vs-host bit comparison, the no-panic check and the check's
# self-test. Ends with the plain line "targets: N passed, M failed".
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

echo "== targets: install =="
if ! command -v qemu-system-arm >/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm || exit 1
fi
qemu-system-arm --version | head -n1
if ! rustup target list --installed | grep -qx thumbv7em-none-eabihf; then
    rustup target add thumbv7em-none-eabihf || exit 1
fi
if ! llvm_tool llvm-nm >/dev/null 2>&1; then
    rustup component add llvm-tools || exit 1
fi

# One target dir for both firmwares: the host-side build-dependency (the
# generator) compiles once.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$TARGETS_DIR/../target/firmware}"

passed=0
failed=0
step() {
    local name="$1"
    shift
    echo "== targets: $name =="
    if "$@"; then
        passed=$((passed + 1))
    else
        echo "FAILED: $name" >&2
        failed=$((failed + 1))
    fi
}
# The board's own output (~0.5 MB) goes to a file; the log gets its last line.
BOARD_DIR="$TARGETS_DIR/../target/boards"
mkdir -p "$BOARD_DIR"
board_run() {
    "$TARGETS_DIR/run-qemu.sh" "$1" >"$BOARD_DIR/$1.txt"
    local status=$?
    tail -n1 "$BOARD_DIR/$1.txt"
    return $status
}
# The host test: the board's bits against the engine run on the host.
board_vs_engine() {
    (cd "$TARGETS_DIR/.." && env -u CARGO_TARGET_DIR cargo run --release -q -p tauforge-workspace-tests --bin compare-board -- \
        examples/humanoid38.toml "$BOARD_DIR/$1.txt")
}
for c in "${FIRMWARES[@]}"; do
    step "$c runs under QEMU" board_run "$c"
    step "$c board == engine" board_vs_engine "$c"
    step "$c no panic" "$TARGETS_DIR/check-no-panic.sh" "$c"
    step "$c no-panic check self-test" "$TARGETS_DIR/check-no-panic.sh" --self-test "$c"
done
step "stm32h743 builds (real chip: build only), tick cannot panic" bash "$TARGETS_DIR/stm32h743/ci.sh"
echo "targets: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
