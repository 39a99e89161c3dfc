#!/usr/bin/env bash
# The generated `inverse_dynamics` built for the default x86-64 CPU (SSE2)
# and for another `-C target-cpu` (default x86-64-v3: AVX2, whose VEX
# arithmetic takes three operands, so no register copy before each
# two-operand SSE op), on talos_full_v2, hyq_no_sensors and ur5_robot
# (not a timed test):
#   1. generates the three crates into target/bench-gen/<robot>, as
#      generated.sh does;
#   2. builds generator/benches/cpu (the emitted crates alone, no engine)
#      twice, into target/bench-gen/cpu-target/{default,CPU};
#   3. checks the two builds give the same output bits on the bench inputs
#      (the default build is held to the engine by generated.sh's check;
#      Rust never contracts a·b + c into an FMA, so the CPU must not change
#      a bit);
#   4. callgrind instructions per call of each build, as generated.sh
#      counts them (run of 1100 calls minus run of 100).
# A consumer setting: the emitted crate cannot choose its callers' target
# CPU. Pinocchio's figures are g++ -O3 for the SSE2 baseline (-march=native
# changes them by ±5 %, ../shared/ANCHORS.md).
# Env: TAUFORGE_ERD_ROBOTS (as generated.sh), CPU (default x86-64-v3).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
OUT="$ROOT/target/bench-gen"
CPU="${CPU:-x86-64-v3}"
mkdir -p "$OUT"
command -v valgrind >/dev/null || { echo "valgrind not installed (apt-get install valgrind)"; exit 1; }
ERD="${TAUFORGE_ERD_ROBOTS:-$(ls -d "$ROOT"/tests/oracle/.venv/lib/*/site-packages/cmeel.prefix/share/example-robot-data/robots 2>/dev/null | head -1)}"
[ -d "$ERD" ] || { echo "example-robot-data not found; set TAUFORGE_ERD_ROBOTS or run tests/oracle/run.sh"; exit 1; }

ROBOTS=(talos_full_v2 hyq_no_sensors ur5_robot)
declare -A URDF=( [talos_full_v2]=talos_data/robots/talos_full_v2.urdf
                  [hyq_no_sensors]=hyq_description/robots/hyq_no_sensors.urdf
                  [ur5_robot]=ur_description/urdf/ur5_robot.urdf )
declare -A FLAGS=( [talos_full_v2]="" [hyq_no_sensors]="" [ur5_robot]="--fixed-base" )
declare -A NV=( [talos_full_v2]=50 [hyq_no_sensors]=18 [ur5_robot]=6 )
declare -A PIN_IN=( [talos_full_v2]=44230 [hyq_no_sensors]=12872 [ur5_robot]=5966 )

echo "== building tauforge" >&2
cargo build --release -p tauforge-cli -q
TF="$ROOT/target/release/tauforge"
for r in "${ROBOTS[@]}"; do
    echo "== generating $r" >&2
    # shellcheck disable=SC2086
    "$TF" generate "$ERD/${URDF[$r]}" ${FLAGS[$r]} --out "$OUT/$r" 2>"$OUT/generate.log" \
        || { cat "$OUT/generate.log"; exit 1; }
done

MANIFEST="$ROOT/generator/benches/cpu/Cargo.toml"
declare -A BIN
for build in default "$CPU"; do
    echo "== building generator/benches/cpu for $build" >&2
    flags=""; [ "$build" = default ] || flags="-C target-cpu=$build"
    CARGO_TARGET_DIR="$OUT/cpu-target/$build" RUSTFLAGS="$flags" \
        cargo build --release -q --manifest-path "$MANIFEST"
    BIN[$build]="$OUT/cpu-target/$build/release/bench-cpu"
done
if ! diff <("${BIN[default]}" bits) <("${BIN[$CPU]}" bits) >&2; then
    echo "the $CPU build's outputs differ in bits from the default build's"; exit 1
fi

count() {
    local out; out=$(mktemp)
    valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect='*call_loop*' \
        "$1" --loop "$2" "$3" >/dev/null 2>&1
    grep -E '^summary:|^totals:' "$out" | head -1 | awk '{print $2}'
    rm -f "$out"
}
declare -A IN
for r in "${ROBOTS[@]}"; do
    for build in default "$CPU"; do
        echo "== callgrind $r $build" >&2
        a=$(count "${BIN[$build]}" "$r" 100); b=$(count "${BIN[$build]}" "$r" 1100)
        [ "$b" -gt "$a" ] || { echo "callgrind counted nothing for $r ($build)"; exit 1; }
        IN[$r,$build]=$(( (b - a) / 1000 ))
    done
done

echo
printf '%-15s %3s | %8s %8s %8s | %6s %6s | %6s %6s\n' robot nv default "$CPU" pin_in g/pin g/pin in/DoF in/DoF
for r in "${ROBOTS[@]}"; do
    awk -v r="$r" -v nv="${NV[$r]}" -v d="${IN[$r,default]}" -v c="${IN[$r,$CPU]}" -v p="${PIN_IN[$r]}" 'BEGIN{
        printf "%-15s %3d | %8d %8d %8d | %6.3f %6.3f | %6.0f %6.0f\n", r, nv, d, c, p, d/p, c/p, d/nv, c/nv }'
done
cat <<NOTE

Callgrind instructions per call of the emitted inverse_dynamics, default target CPU and
-C target-cpu=$CPU (outputs bit-identical, checked above). g/pin: against Pinocchio 4.1
(SSE2 baseline); goal <= 0.333. in/DoF: longer goal <= 180.
NOTE
