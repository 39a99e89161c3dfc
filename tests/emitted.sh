#!/usr/bin/env bash
# Generates the bundled robots' crates and runs each crate's own
# equivalence test (10,000 random states, bit for bit against the engine):
# humanoid38 in f64 and f32, lower_body16 in f32, talos_reduced in f64
# (each with its controller: tests/controller.rs, 10,000 states). The tests
# are each crate's companion crate equivalence/ (the crate itself does not
# depend on the engine, so that it builds anywhere).
# All emitted crates share one target dir so the engine compiles once; each
# gets its own package name (--name) so cargo never mixes up their binaries.
# Then: a crate copied out of the repository builds for a board with nothing
# but crates.io, and the crates build for two more no_std targets.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
# talos_reduced comes from pip's example-robot-data (the oracle's venv).
if [ -z "${EXAMPLE_ROBOT_DATA:-}" ]; then
    EXAMPLE_ROBOT_DATA="$(bash tests/oracle/run.sh --robots-dir)"
    export EXAMPLE_ROBOT_DATA
fi
OUT="$ROOT/target/emitted"
# The generator and the companions in one target dir, as in the README's
# main command: the companions then reuse the generator's build of every
# crates.io crate (checked below).
export CARGO_TARGET_DIR="$OUT/target"
cargo build --release -p tauforge-cli
TF="$CARGO_TARGET_DIR/release/tauforge"
run() { # name input args...
    local name=$1 input=$2; shift 2
    # (generate also writes the workspace's lock file into equivalence/: the
    # same dependency versions as the sweep, which shares this target dir.)
    "$TF" generate "$input" --out "$OUT/$name" --name "$name" "$@"
    local log="$OUT/$name.test.log"
    if ! cargo test --release --manifest-path "$OUT/$name/equivalence/Cargo.toml" -- --nocapture >"$log" 2>&1; then
        cat "$log"
        echo "equivalence test failed: $name"
        exit 1
    fi
    # The engine's path crates are built again for the companion (cargo
    # hashes a path crate by its path relative to the workspace root), but
    # no crates.io crate: the companion's features of each must be the
    # generator's (see templates/equivalence.Cargo.toml). Checked on the
    # feature sets (whatever the target dir holds) and on the build log.
    local tree=(-e normal,build -f '{p} [{f}]' --prefix none)
    local differ
    differ="$(comm -13 <(cargo tree -p tauforge-cli "${tree[@]}" | sed 's/ (\*)//' | sort -u) \
        <(cargo tree --manifest-path "$OUT/$name/equivalence/Cargo.toml" "${tree[@]}" -e dev | sed 's/ (\*)//' | sort -u) |
        grep -v "^$name-equivalence " || true)"
    if [ -n "$differ" ] || grep -E '^ +Compiling [^ ]+ v[^ ]+$' "$log"; then
        echo "$name: the equivalence tests build crates.io crates with other features than the generator's build;"
        echo "align them in templates/equivalence.Cargo.toml. Differing packages (companion's side):"
        echo "$differ"
        exit 1
    fi
    # The table of compared values, zero-sign cases and mismatches.
    sed -n '/random states/,/^test /p' "$log"
}
run humanoid38_f64 examples/humanoid38.toml
run humanoid38_f32 examples/humanoid38.toml --scalar f32
run lower_body16_f32 examples/lower_body16.toml
run talos_reduced_f64 examples/talos_reduced.toml

# A generated crate committed elsewhere builds on a machine without tauforge:
# copy one with a controller (so with the vendored tauforge-runtime/) out of
# the repository, build it for the Cortex-M4F in its own target dir, and
# check that cargo loaded no package from outside the copy but crates.io's.
PORT="$(mktemp -d)"
trap 'rm -rf "$PORT"' EXIT
cp -r "$OUT/lower_body16_f32" "$PORT/robot"
rm -rf "$PORT/robot/Cargo.lock" "$PORT/robot/target" "$PORT/robot/equivalence/target"
(cd "$PORT/robot" && env -u CARGO_TARGET_DIR cargo build --release --lib --target thumbv7em-none-eabihf -q)
(cd "$PORT/robot" && env -u CARGO_TARGET_DIR cargo metadata --format-version 1 --filter-platform thumbv7em-none-eabihf) |
    python3 -c '
import json, sys
copy, meta = sys.argv[1], json.load(sys.stdin)
bad = [p["manifest_path"] for p in meta["packages"]
       if not (p["manifest_path"].startswith(copy + "/") or (p["source"] or "").startswith(("registry+", "sparse+")))]
if bad:
    sys.exit("the copied crate loads packages from outside the copy: " + ", ".join(bad))
names = sorted(p["name"] for p in meta["packages"])
print("built the copied crate for thumbv7em-none-eabihf with only", ", ".join(names))
' "$(cd "$PORT/robot" && pwd -P)"
ls "$PORT"/robot/target/thumbv7em-none-eabihf/release/liblower_body16_f32.rlib >/dev/null

# The emitted crate builds for other no_std targets too.
for target in thumbv8m.main-none-eabihf riscv32imac-unknown-none-elf; do
    for crate in humanoid38_f32 humanoid38_f64; do
        (cd "$OUT/$crate" && cargo build --release --lib --target "$target" -q)
        echo "built $crate for $target"
    done
done
