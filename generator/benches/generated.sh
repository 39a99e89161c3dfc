#!/usr/bin/env bash
# Generated `inverse_dynamics` against the engine's RNEA and Pinocchio 4.1,
# on talos_full_v2, hyq_no_sensors and ur5_robot (not a timed test):
#   1. generates the three crates into target/bench-gen/<robot> (generation
#      time: median of 5 runs of `tauforge generate`, wall clock);
#   2. builds generator/benches/generated (a standalone crate depending on
#      the three emitted crates and on tauforge) and checks generated == engine;
#   3. ns per call, generated and engine (median of interleaved batches);
#   4. callgrind instructions per call: only `call_loop_*` is counted, and a
#      run of N0 calls is subtracted from one of N1 so set-up cancels;
#   5. release build time of the talos_full_v2 crate alone (median of 3,
#      `cargo clean -p talos` between, so libm stays built);
#   6. `.text` size of `inverse_dynamics` for thumbv7em-none-eabihf, talos
#      crate in f32 and f64 (rlib, release profile of the emitted crate; f64
#      also with -C target-cpu=cortex-m7, the double-precision FPU).
# Pinocchio 4.1 figures: g++ -O3 on this machine kind (../shared/ANCHORS.md).
# Env: TAUFORGE_ERD_ROBOTS (robots/ of example-robot-data; default: the
# oracle venv), ROUNDS (timing batches, default 31), SKIP_BUILD_TIME=1, SKIP_THUMB=1.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
OUT="$ROOT/target/bench-gen"
mkdir -p "$OUT"
command -v valgrind >/dev/null || { echo "valgrind not installed (apt-get install valgrind)"; exit 1; }
ERD="${TAUFORGE_ERD_ROBOTS:-$(ls -d "$ROOT"/tests/oracle/.venv/lib/*/site-packages/cmeel.prefix/share/example-robot-data/robots 2>/dev/null | head -1)}"
[ -d "$ERD" ] || { echo "example-robot-data not found; set TAUFORGE_ERD_ROBOTS or run tests/oracle/run.sh"; exit 1; }
export TAUFORGE_ERD_ROBOTS="$ERD"
LLVM_BIN="$(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin"

ROBOTS=(talos_full_v2 hyq_no_sensors ur5_robot)
declare -A URDF=( [talos_full_v2]=talos_data/robots/talos_full_v2.urdf
                  [hyq_no_sensors]=hyq_description/robots/hyq_no_sensors.urdf
                  [ur5_robot]=ur_description/urdf/ur5_robot.urdf )
declare -A FLAGS=( [talos_full_v2]="" [hyq_no_sensors]="" [ur5_robot]="--fixed-base" )
declare -A PIN_NS=( [talos_full_v2]=6650 [hyq_no_sensors]=1760 [ur5_robot]=840 )
declare -A PIN_IN=( [talos_full_v2]=44230 [hyq_no_sensors]=12872 [ur5_robot]=5966 )

median() { sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}'; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN{printf "%.3f", b-a}'; }

echo "== building tauforge" >&2
cargo build --release -p tauforge-cli -q
TF="$ROOT/target/release/tauforge"

# 1. generation, median of 5 (the last run's crate is kept)
declare -A GEN_S OPS
for r in "${ROBOTS[@]}"; do
    echo "== generating $r" >&2
    ts=()
    for _ in 1 2 3 4 5; do
        t0=$(now)
        # shellcheck disable=SC2086
        "$TF" generate "$ERD/${URDF[$r]}" ${FLAGS[$r]} --out "$OUT/$r" 2>"$OUT/generate.log" \
            || { cat "$OUT/generate.log"; exit 1; }
        ts+=("$(since "$t0")")
    done
    GEN_S[$r]=$(printf '%s\n' "${ts[@]}" | median)
    # "Total ops: N" of the doc comment right above `pub fn inverse_dynamics`
    OPS[$r]=$(awk '/Total ops:/{n=$0; sub(/.*Total ops: /,"",n); sub(/ .*/,"",n)} /pub fn inverse_dynamics/{print n; exit}' "$OUT/$r/src/dynamics.rs")
done
"$TF" generate "$ERD/${URDF[talos_full_v2]}" --scalar f32 --out "$OUT/talos_full_v2_f32" 2>"$OUT/generate.log" \
    || { cat "$OUT/generate.log"; exit 1; }

# 2. the bench binary
echo "== building the bench crate" >&2
export CARGO_TARGET_DIR="$OUT/target"
cargo build --release -q --manifest-path "$ROOT/generator/benches/generated/Cargo.toml"
BIN="$CARGO_TARGET_DIR/release/bench-generated"
"$BIN" check >&2 || { echo "generated inverse_dynamics differs from the engine"; exit 1; }

# 3. time
echo "== timing" >&2
declare -A NV GEN_NS ENG_NS
while read -r _ r nv g e; do NV[$r]=$nv; GEN_NS[$r]=$g; ENG_NS[$r]=$e; done < <("$BIN" time "${ROUNDS:-31}")

# 4. callgrind
count() {
    local out; out=$(mktemp)
    valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect='*call_loop*' \
        "$BIN" --loop "$1" "$2" "$3" >/dev/null 2>&1
    grep -E '^summary:|^totals:' "$out" | head -1 | awk '{print $2}'
    rm -f "$out"
}
declare -A GEN_IN ENG_IN
for r in "${ROBOTS[@]}"; do
    echo "== callgrind $r" >&2
    for w in gen engine; do
        a=$(count "$w" "$r" 100); b=$(count "$w" "$r" 1100)
        v=$(( (b - a) / 1000 ))
        if [ "$w" = gen ]; then GEN_IN[$r]=$v; else ENG_IN[$r]=$v; fi
    done
done
unset CARGO_TARGET_DIR

# 5. build time of the emitted talos crate alone
BUILD_S="-"
if [ -z "${SKIP_BUILD_TIME:-}" ]; then
    echo "== build time of the talos_full_v2 crate (3 builds)" >&2
    ( cd "$OUT/talos_full_v2" && cargo build --release -q )   # dependencies
    ts=()
    for _ in 1 2 3; do
        ( cd "$OUT/talos_full_v2" && cargo clean -q --release -p talos )
        t0=$(now)
        ( cd "$OUT/talos_full_v2" && cargo build --release -q )
        ts+=("$(since "$t0")")
    done
    BUILD_S=$(printf '%s\n' "${ts[@]}" | median)
fi

# 6. thumbv7em-none-eabihf .text size of inverse_dynamics (talos rlib, release
#    profile of the emitted crate): f32 and f64 for the target's default CPU
#    (FPv4-SP: f64 is soft-float, one __aeabi_d* call per operation), and f64
#    with -C target-cpu=cortex-m7 (FPv5-D16, as targets/cortex-m7 builds it).
declare -A THUMB=( [f32]="-" [f64]="-" [f64_m7]="-" )
thumb_size() {  # DIR KEY [RUSTFLAGS]
    local td="$1/target/thumb-$2"
    echo "== thumbv7em-none-eabihf build, talos $2" >&2
    ( cd "$1" && CARGO_TARGET_DIR="$td" RUSTFLAGS="${3:-}" cargo build --release -q --target thumbv7em-none-eabihf )
    local hex
    hex=$("$LLVM_BIN/llvm-nm" -S --size-sort "$td/thumbv7em-none-eabihf/release/libtalos.rlib" 2>/dev/null \
        | awk '$4 ~ /inverse_dynamics/ {print $2; exit}')
    [ -n "$hex" ] && THUMB[$2]=$(( 16#$hex ))
}
if [ -z "${SKIP_THUMB:-}" ]; then
    [ -x "$LLVM_BIN/llvm-nm" ] || { echo "llvm-nm missing: rustup component add llvm-tools"; exit 1; }
    thumb_size "$OUT/talos_full_v2_f32" f32
    thumb_size "$OUT/talos_full_v2" f64
    thumb_size "$OUT/talos_full_v2" f64_m7 "-C target-cpu=cortex-m7"
fi

# the table
echo
printf '%-15s %3s %6s %6s | %8s %8s %8s %5s %5s | %8s %8s %8s %5s %5s | %6s %6s %5s\n' \
    robot nv gen_s ops gen_ns eng_ns pin_ns g/e g/pin gen_in eng_in pin_in g/e g/pin in/DoF pin/3 in/op
for r in "${ROBOTS[@]}"; do
    awk -v r="$r" -v nv="${NV[$r]}" -v gs="${GEN_S[$r]}" -v ops="${OPS[$r]}" \
        -v gn="${GEN_NS[$r]}" -v en="${ENG_NS[$r]}" -v pn="${PIN_NS[$r]}" \
        -v gi="${GEN_IN[$r]}" -v ei="${ENG_IN[$r]}" -v pi="${PIN_IN[$r]}" 'BEGIN{
        printf "%-15s %3d %6.2f %6d | %8.0f %8.0f %8.0f %5.2f %5.2f | %8d %8d %8d %5.2f %5.3f | %6.0f %6.0f %5.2f\n",
            r, nv, gs, ops, gn, en, pn, gn/en, gn/pn, gi, ei, pi, gi/ei, gi/pi, gi/nv, pi/3, gi/ops }'
done
echo
printf 'talos_full_v2 crate, release build from clean (median of 3): %s s (target <= 30 s)\n' "$BUILD_S"
printf 'inverse_dynamics .text, thumbv7em-none-eabihf, talos_full_v2: f32 %s B, f64 %s B (soft-float), f64 %s B (-C target-cpu=cortex-m7)\n' \
    "${THUMB[f32]}" "${THUMB[f64]}" "${THUMB[f64_m7]}"
cat <<'NOTE'

gen_s: generation wall time, median of 5 (target <= 2 s). ops: "Total ops" of the doc header.
*_ns: ns per call, median of interleaved batches (gen = emitted inverse_dynamics, eng = engine
rnea, pin = Pinocchio 4.1); *_in: callgrind instructions per call of the call loop. g/pin on
instructions: goal <= 0.333 (3x fewer), in/DoF: longer goal <= 180. in/op: instructions / ops.
NOTE
