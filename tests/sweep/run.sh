#!/usr/bin/env bash
# Breadth sweep: `tauforge generate` + the emitted crate's equivalence test on
# the URDFs of example-robot-data, next to whether Pinocchio loads them.
# See README.md beside this file.
#
#   tests/sweep/run.sh [--all | --ci] [--out FILE] [--samples N] [--only SUBSTRING]
#
#   --all          every robot of robots.tsv (default); writes tests/sweep/results.md
#   --ci           the robots with ci = yes; writes target/sweep/results-ci.md
#   --out FILE     where to write the Markdown table
#   --samples N    random states per equivalence test (TAUFORGE_SAMPLES; default 10000)
#   --only SUB     only the robots whose path contains SUB (for debugging)
#   --base B       load every robot with base B (floating or fixed) instead of robots.tsv's
#   --gen-args A   extra arguments for tauforge generate, e.g. "--scalar f32"
#                  (with --base or --gen-args, the default --out is target/sweep/results-variant.md)
#
# Exit status 1 if a robot does not meet its `expect` (pass: loads, generates
# and is bit-for-bit equivalent; reject: refused with a clear error), if
# anything panics, or if our nv differs from Pinocchio's.
set -uo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
MODE=all
OUT=""
SAMPLES="${TAUFORGE_SAMPLES:-10000}"
ONLY=""
BASE_OVERRIDE=""
GEN_ARGS=""
while [ $# -gt 0 ]; do
    case "$1" in
        --all) MODE=all ;;
        --ci) MODE=ci ;;
        --out) OUT="$2"; shift ;;
        --out=*) OUT="${1#--out=}" ;;
        --samples) SAMPLES="$2"; shift ;;
        --samples=*) SAMPLES="${1#--samples=}" ;;
        --only) ONLY="$2"; shift ;;
        --only=*) ONLY="${1#--only=}" ;;
        --base) BASE_OVERRIDE="$2"; shift ;;
        --base=*) BASE_OVERRIDE="${1#--base=}" ;;
        --gen-args) GEN_ARGS="$2"; shift ;;
        --gen-args=*) GEN_ARGS="${1#--gen-args=}" ;;
        -h|--help) sed -n '2,20p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "sweep: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done

# One target directory for the generator and every emitted crate, so the
# engine (their companions' dev-dependency) compiles once.
# SWEEP_TARGET_DIR overrides it (e.g. to share tests/emitted.sh's engine build).
export CARGO_TARGET_DIR="${SWEEP_TARGET_DIR:-$ROOT/target/sweep}"
case "$BASE_OVERRIDE" in ""|floating|fixed) ;; *) echo "sweep: --base floating|fixed" >&2; exit 2 ;; esac
if [ -z "$OUT" ]; then
    if [ -n "$BASE_OVERRIDE$GEN_ARGS" ]; then OUT="$CARGO_TARGET_DIR/results-variant.md"
    elif [ "$MODE" = all ]; then OUT="$HERE/results.md"; else OUT="$CARGO_TARGET_DIR/results-$MODE.md"; fi
fi
case "$OUT" in /*) ;; *) OUT="$PWD/$OUT" ;; esac
mkdir -p "$CARGO_TARGET_DIR/crates" "$CARGO_TARGET_DIR/logs" "$(dirname "$OUT")"
CRATES="$CARGO_TARGET_DIR/crates"
LOGS="$CARGO_TARGET_DIR/logs"

# Pinocchio and example-robot-data: the oracle's venv (tests/oracle/run.sh
# creates it; so do we, the same way, if it is missing).
VENV="$ROOT/tests/oracle/.venv"
PY="$VENV/bin/python"
if [ ! -x "$PY" ]; then
    echo "sweep: creating $VENV" >&2
    python3 -m venv "$VENV" && "$PY" -m pip install --disable-pip-version-check -q -r "$ROOT/tests/oracle/requirements.txt" \
        && cp "$ROOT/tests/oracle/requirements.txt" "$VENV/.oracle-requirements" || { echo "sweep: cannot set up $VENV" >&2; exit 1; }
fi
ROBOTS="${ERD_ROBOTS:-$("$PY" -c 'import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).parent.parent / "cmeel.prefix/share/example-robot-data/robots")' 2>/dev/null)}"
if [ ! -d "$ROBOTS" ]; then
    ROBOTS="$(ls -d "$VENV"/lib/python3*/site-packages/cmeel.prefix/share/example-robot-data/robots 2>/dev/null | head -1)"
fi
[ -d "$ROBOTS" ] || { echo "sweep: example-robot-data not found under $VENV" >&2; exit 1; }

T0=$(date +%s)
echo "== building tauforge (CARGO_TARGET_DIR=$CARGO_TARGET_DIR) =="
(cd "$ROOT" && cargo build --release -p tauforge-cli) || { echo "sweep: cargo build failed" >&2; exit 1; }
BIN="$CARGO_TARGET_DIR/release/tauforge"

# The robots to run: path base lenient ci expect note.
SEL="$LOGS/selection.tsv"
grep -v '^#' "$HERE/robots.tsv" | tail -n +2 | awk -F'\t' -v mode="$MODE" -v only="$ONLY" \
    -v base="$BASE_OVERRIDE" 'BEGIN {OFS = "\t"}
    NF >= 5 && (mode == "all" || $4 == "yes") && (only == "" || index($1, only) > 0) {if (base != "") $2 = base; print}' > "$SEL"
N=$(wc -l < "$SEL")
[ "$N" -gt 0 ] || { echo "sweep: no robot selected" >&2; exit 2; }

# Whether Pinocchio loads each, with the same base: path -> "ok NV" or "error MESSAGE".
PIN="$LOGS/pinocchio.tsv"
# Coupled mimics (--gen-args --couple-mimic): Pinocchio's mimic = True.
MIMIC=0
case " $GEN_ARGS " in *" --couple-mimic "*) MIMIC=1 ;; esac
"$PY" - "$ROBOTS" "$SEL" "$MIMIC" > "$PIN" 2> "$LOGS/pinocchio.stderr" <<'EOF'
import sys
import pinocchio as pin
robots, sel, mimic = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
for line in open(sel):
    path, base = line.rstrip("\n").split("\t")[:2]
    try:
        if base == "floating":
            m = pin.buildModelFromUrdf(f"{robots}/{path}", pin.JointModelFreeFlyer(), mimic=mimic)
        else:
            m = pin.buildModelFromUrdf(f"{robots}/{path}", mimic=mimic)
        print(f"{path}\tok\t{m.nv}")
    except Exception as e:  # noqa: BLE001 - any failure is "does not load"
        msg = (str(e).strip().splitlines() or [type(e).__name__])[0].replace(robots + "/", "")
        print(f"{path}\terror\t{msg}")
EOF
[ -s "$PIN" ] || { echo "sweep: the Pinocchio check failed, see $LOGS/pinocchio.stderr" >&2; exit 1; }

RES="$LOGS/results.tsv"
: > "$RES"
k=0
while IFS=$'\t' read -r path base lenient ci expect note <&3; do
    k=$((k + 1))
    id="$(echo "${path%.urdf}" | tr '/' '_' | tr -c 'A-Za-z0-9_\n' '_')"
    dir="$CRATES/$id"
    glog="$LOGS/$id.generate.log"
    tlog="$LOGS/$id.test.log"
    rm -f "$glog" "$tlog"
    # A package name of its own: crates of the same name in one target
    # directory would reuse each other's stale test binaries.
    flags=(--name "$id")
    [ "$base" = fixed ] && flags+=(--fixed-base)
    [ "$lenient" = yes ] && flags+=(--lenient)
    # shellcheck disable=SC2206 # word splitting of --gen-args is intended
    [ -z "$GEN_ARGS" ] || flags+=($GEN_ARGS)
    pin_line="$(awk -F'\t' -v p="$path" '$1 == p' "$PIN")"
    pin_status="$(echo "$pin_line" | cut -f2)"
    pin_info="$(echo "$pin_line" | cut -f3)"
    t_start=$(date +%s.%N)
    nv="-"; ops="-"; warns=0; outcome=""; detail=""
    timeout 600 "$BIN" generate "$ROBOTS/$path" --out "$dir" ${flags[@]+"${flags[@]}"} < /dev/null > "$glog" 2>&1
    grc=$?
    if [ $grc -eq 101 ] || grep -q "panicked at" "$glog"; then
        outcome="PANIC"; detail="tauforge generate: $(grep -m1 -A1 'panicked at' "$glog" | tr '\n' ' ')"
    elif [ $grc -eq 124 ]; then
        outcome="TIMEOUT"; detail="tauforge generate took over 600 s"
    elif [ $grc -ge 128 ]; then
        outcome="PANIC"; detail="tauforge generate killed by signal $((grc - 128))"
    elif [ $grc -ne 0 ]; then
        err="$(grep -m1 '^error: ' "$glog")"
        if [ -n "$err" ]; then
            outcome="fails-clearly"; detail="${err#error: }"
        else
            outcome="fails-UNCLEAR"; detail="exit $grc: $(head -1 "$glog")"
        fi
    else
        nv="$(sed -n 's/^generated .*, nv \([0-9]*\),.*/\1/p' "$glog" | head -1)"
        ops="$(awk '$1 == "inverse_dynamics" && $3 == "ops" {print $2; exit}' "$glog")"
        warns=$(grep -c '^warning: ' "$glog")
        # The tests are the crate's companion equivalence/ (generate gives it the
        # workspace's lock file: the engine builds with the workspace's versions).
        TAUFORGE_SAMPLES="$SAMPLES" timeout 1800 cargo test --release --manifest-path "$dir/equivalence/Cargo.toml" \
            < /dev/null > "$tlog" 2>&1
        trc=$?
        if [ $trc -eq 0 ] && grep -q "equivalence_with_the_engine ... ok" "$tlog"; then
            outcome="pass"
        elif grep -q "not bit-for-bit equivalent" "$tlog"; then
            outcome="MISMATCH"
            detail="$(grep -m1 -E '^[a-z_]+(\([^)]*\))?: sample [0-9]+' "$tlog")"
            [ -n "$detail" ] || detail="$(grep -m1 -A12 'not bit-for-bit' "$tlog" | awk '$NF > 0 && NF == 5' | head -1)"
        elif [ $trc -eq 124 ]; then
            outcome="TIMEOUT"; detail="cargo test took over 1800 s"
        elif grep -qE '^error(\[E[0-9]+\])?:' "$tlog" && ! grep -q "Running tests/equivalence.rs" "$tlog"; then
            outcome="BUILD-ERROR"; detail="$(grep -m1 -E '^error(\[E[0-9]+\])?:' "$tlog")"
        elif grep -q "panicked at" "$tlog"; then
            outcome="PANIC"; detail="equivalence test: $(grep -m1 -A1 'panicked at' "$tlog" | tail -1)"
        else
            outcome="TEST-FAIL"; detail="cargo test exit $trc"
        fi
    fi
    t_end=$(date +%s.%N)
    secs=$(awk -v a="$t_start" -v b="$t_end" 'BEGIN {printf "%.1f", b - a}')
    # Verdict against the expectation and Pinocchio.
    ok=yes
    case "$outcome" in
        PANIC|MISMATCH|BUILD-ERROR|TEST-FAIL|TIMEOUT|fails-UNCLEAR) ok=no ;;
    esac
    if [ "$expect" = pass ] && [ "$outcome" != pass ]; then ok=no; fi
    if [ "$expect" = reject ] && [ "$outcome" != fails-clearly ]; then ok=no; detail="expected a clear rejection. $detail"; fi
    if [ "$pin_status" = ok ] && [ "$nv" != "-" ] && [ "$nv" != "$pin_info" ]; then
        ok=no; detail="nv $nv here, $pin_info in Pinocchio. $detail"
    fi
    detail="${detail//$ROBOTS\//}"
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' \
        "$path" "$base" "$lenient" "$expect" "$nv" "$ops" "$pin_status" "$pin_info" "$outcome" "$detail" "$secs" "$ok" "$warns" >> "$RES"
    mark=""; [ "$ok" = yes ] || mark="   <-- FAIL"
    printf '[%2d/%d] %-62s %-9s nv %-4s ops %-7s pin %-5s %-14s %6ss%s\n' \
        "$k" "$N" "$path" "$base" "$nv" "$ops" "$pin_status" "$outcome" "$secs" "$mark"
    [ -z "$detail" ] || printf '        %s\n' "${detail:0:300}"
done 3< "$SEL"
T1=$(date +%s)

"$PY" - "$RES" "$OUT" "$MODE" "$SAMPLES" "$((T1 - T0))" "$ROBOTS" "$BASE_OVERRIDE" "$GEN_ARGS" <<'EOF'
import collections, datetime, platform, subprocess, sys
res, out, mode, samples, total, robots, base_override, gen_args = sys.argv[1:9]
rows = [l.rstrip("\n").split("\t") for l in open(res) if l.strip()]
def cell(s):
    return s.replace("|", "\\|")
counts = collections.Counter(r[8] for r in rows)
failed = [r for r in rows if r[11] != "yes"]
pin_ok = sum(1 for r in rows if r[6] == "ok")
try:
    import importlib.metadata as md
    pin_v, erd_v = md.version("pin"), md.version("example-robot-data")
except Exception:  # noqa: BLE001
    pin_v = erd_v = "?"
rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
lines = [
    f"# tauforge breadth sweep ({mode})",
    "",
    "Generated by `tests/sweep/run.sh" + ("" if mode == "all" else f" --{mode}")
    + (f" --base {base_override}" if base_override else "")
    + (f" --gen-args '{gen_args}'" if gen_args else "") + "`; see `tests/sweep/README.md`.",
    "",
    f"- {len(rows)} URDFs of example-robot-data {erd_v}; Pinocchio {pin_v} loads {pin_ok} of them (with the same base and mimic option).",
    f"- {samples} random states per equivalence test; {rustc}; {platform.machine()}, {datetime.date.today().isoformat()}.",
    f"- Wall time {int(total) // 60} min {int(total) % 60} s, including the build of tauforge (the engine was already compiled: see README).",
    "- Outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ".",
    f"- Verdict: {'**all robots as expected**' if not failed else f'**{len(failed)} robot(s) NOT as expected**: ' + ', '.join(r[0] for r in failed)}.",
    "",
    "DoF is nv (6 of it the free flyer for a floating base); ops is the operation count of the emitted",
    "`inverse_dynamics` (add, mul, div, neg, sqrt, sin/cos); time is generate + `cargo test --release`.",
    "",
    "| # | robot | base | lenient | DoF | ops | Pinocchio | outcome | time (s) |",
    "|---:|---|---|---|---:|---:|---|---|---:|",
]
for i, r in enumerate(rows, 1):
    path, base, lenient, expect, nv, ops, pin_status, pin_info, outcome, detail, secs, ok, warns = r
    pin = f"loads (nv {pin_info})" if pin_status == "ok" else f"rejects: {pin_info}"
    o = f"**{outcome}**" if outcome not in ("pass", "fails-clearly") else outcome
    if detail:
        o += f": {detail}"
    if lenient == "yes" and warns != "0":
        o += f" ({warns} warnings)"
    if expect == "reject":
        o += " (expected)" if ok == "yes" else ""
    if ok != "yes":
        o += " **NOT AS EXPECTED**"
    lines.append(f"| {i} | `{cell(path)}` | {base} | {lenient} | {nv} | {ops} | {cell(pin)} | {cell(o)} | {secs} |")
open(out, "w").write("\n".join(lines) + "\n")
print("\n" + "\n".join(lines[4:9]))
print(f"table written to {out}")
sys.exit(1 if failed else 0)
EOF
