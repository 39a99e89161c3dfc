#!/usr/bin/env bash
# Generates the bundled robots' crates and runs each crate's own
# equivalence test (10,000 random states, bit for bit against the engine):
# humanoid38 in f64 and f32, lower_body16 in f32, talos_reduced in f64
# (each with its controller: tests/controller.rs, 10,000 states).
# All emitted crates share one target dir so the engine compiles once; each
# gets its own package name (--name) so cargo never mixes up their binaries.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
cargo build --release -p tauforge-cli
# talos_reduced comes from pip's example-robot-data (the oracle's venv).
if [ -z "${EXAMPLE_ROBOT_DATA:-}" ]; then
    EXAMPLE_ROBOT_DATA="$(bash tests/oracle/run.sh --robots-dir)"
    export EXAMPLE_ROBOT_DATA
fi
TF="$ROOT/target/release/tauforge"
OUT="$ROOT/target/emitted"
export CARGO_TARGET_DIR="$OUT/target"
run() { # name input args...
    local name=$1 input=$2; shift 2
    "$TF" generate "$input" --out "$OUT/$name" --name "$name" "$@"
    # The workspace's lock file: the same dependency versions as the sweep,
    # which shares this target dir, so the engine builds once.
    cp "$ROOT/Cargo.lock" "$OUT/$name/Cargo.lock"
    local log="$OUT/$name.test.log"
    if ! (cd "$OUT/$name" && cargo test --release -- --nocapture >"$log" 2>&1); then
        cat "$log"
        echo "equivalence test failed: $name"
        exit 1
    fi
    # The table of compared values, zero-sign cases and mismatches.
    sed -n '/random states/,/^test /p' "$log"
}
run humanoid38_f64 examples/humanoid38.toml
run humanoid38_f32 examples/humanoid38.toml --scalar f32
run lower_body16_f32 examples/lower_body16.toml
run talos_reduced_f64 examples/talos_reduced.toml

# The emitted crate builds for other no_std targets too.
for target in thumbv8m.main-none-eabihf riscv32imac-unknown-none-elf; do
    for crate in humanoid38_f32 humanoid38_f64; do
        (cd "$OUT/$crate" && cargo build --release --lib --target "$target" -q)
        echo "built $crate for $target"
    done
done
