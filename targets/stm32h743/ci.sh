#!/usr/bin/env bash
# Usage: bash targets/stm32h743/ci.sh
#
# The STM32H743 firmware's CI stage: it only builds (nothing here can run
# without the board). Release build for thumbv7em-none-eabihf, cortex-m7
# (its .cargo/config.toml); prints the build time and the section sizes;
# proves that the TIM2 tick cannot reach panicking code
# (check-tick-no-panic.py) and that the check can fail (from `main`, which
# logs through defmt-rtt's panicking reentrancy guard, it must fail).
# Target dir: CARGO_TARGET_DIR if set (targets/ci.sh shares one with the
# QEMU boards, so the generator build-dependency compiles once), else
# targets/stm32h743/target.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh"
dir="$TARGETS_DIR/stm32h743"

if ! rustup target list --installed | grep -qx thumbv7em-none-eabihf; then
    rustup target add thumbv7em-none-eabihf
fi
start=$SECONDS
elf="$(build_firmware "$dir")"
echo "stm32h743: release build in $((SECONDS - start)) s: $elf"
"$(llvm_tool llvm-size)" -A "$elf" | grep -E '^\.(vector_table|text|rodata|data|bss|uninit) '

objdump="$(llvm_tool llvm-objdump)"
python3 "$dir/check-tick-no-panic.py" "$objdump" "$elf"
if python3 "$dir/check-tick-no-panic.py" "$objdump" "$elf" main >/dev/null 2>&1; then
    echo "FAIL: check-tick-no-panic.py passed from main, which does reach a panic: the check cannot fail" >&2
    exit 1
fi
echo "ok   check-tick-no-panic.py self-test: fails from main, as it must"
