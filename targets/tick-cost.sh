#!/usr/bin/env bash
# Usage: bash targets/tick-cost.sh [--update-baseline] [ROBOT...]
#
# The instruction, stack and memory table of one control tick on the QEMU
# boards (docs/boards.md), for each robot (default: humanoid38 talos_reduced),
# board (Cortex-M4F f32, Cortex-M7 f64) and controller kind:
#
# 1. generates the modules with `tauforge generate` from the robot's config in
#    examples/ (kind `lqr` with `[[reduced]]` k2 and k5 added where the config
#    has none, and the same config with `kind = "lqr-momentum"`);
# 2. builds targets/tick-cost/ (release, fat LTO) for the board and runs it
#    under QEMU with the instruction-counting plugin (targets/insn-count,
#    QEMU's TCG plugin API v1): each tick runs between two marker functions,
#    with the stack painted below it;
# 3. prints the table (also target/tick-cost/table.md) and the per-call
#    counts (target/tick-cost/results.tsv), and compares the median and worst
#    instructions with the committed baseline targets/tick-cost.baseline: any
#    figure more than 2 % above it fails (exit 1); `--update-baseline`
#    rewrites the baseline instead.
#
# Needs EXAMPLE_ROBOT_DATA for talos_reduced (tests/run.sh exports it; else
# it is taken from `bash tests/oracle/run.sh --robots-dir`). Ends with the
# plain line "tick-cost: N passed, M failed".
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
ROOT="$(cd "$TARGETS_DIR/.." && pwd)"
OUT="$ROOT/target/tick-cost"
BASELINE="$TARGETS_DIR/tick-cost.baseline"
TOLERANCE=0.02

update=0
robots=()
for a in "$@"; do
    case "$a" in
        --update-baseline) update=1 ;;
        -*) echo "usage: $0 [--update-baseline] [ROBOT...]" >&2; exit 2 ;;
        *) robots+=("$a") ;;
    esac
done
[[ ${#robots[@]} -gt 0 ]] || robots=(humanoid38 talos_reduced)
BOARDS=(cortex-m4f cortex-m7)

die() { echo "error: $*" >&2; exit 1; }
command -v qemu-system-arm >/dev/null || die "qemu-system-arm missing: apt-get install -y qemu-system-arm"
echo "tick-cost: $(qemu-system-arm --version | awk 'NR == 1') (the plugin uses the TCG plugin API v1, as QEMU 7.2 of Debian 12)" >&2
NM="$(llvm_tool llvm-nm)" || exit 1
SIZE="$(llvm_tool llvm-size)" || exit 1
OBJDUMP="$(llvm_tool llvm-objdump)" || exit 1
mkdir -p "$OUT/configs" "$OUT/modules" "$OUT/runs"

if [[ -z "${EXAMPLE_ROBOT_DATA:-}" ]]; then
    EXAMPLE_ROBOT_DATA="$(bash "$ROOT/tests/oracle/run.sh" --robots-dir)" || die "no EXAMPLE_ROBOT_DATA"
    export EXAMPLE_ROBOT_DATA
fi

echo "== tick-cost: build the generator and the plugin ==" >&2
(cd "$ROOT" && cargo build --release -q -p tauforge-cli) || die "tauforge-cli build failed"
TAUFORGE="$ROOT/target/release/tauforge"
(cd "$TARGETS_DIR/insn-count" && CARGO_TARGET_DIR="$OUT/plugin" cargo build --release -q) ||
    die "plugin build failed"
PLUGIN="$OUT/plugin/release/libtauforge_insn_count.so"

# config ROBOT VARIANT: writes the config variant (lqr | momentum) into
# $OUT/configs with the URDF path made absolute; prints its path.
config() {
    local robot="$1" variant="$2" src="$ROOT/examples/$1.toml" dst="$OUT/configs/$1-$2.toml"
    [[ -f "$src" ]] || die "no config $src"
    local urdf
    urdf="$(sed -n 's/^urdf = "\(.*\)"$/\1/p' "$src")"
    [[ "$urdf" == /* || "$urdf" == '${'* ]] || urdf="$ROOT/examples/$urdf"
    local first_pose
    first_pose="$(awk '/^\[\[poses\]\]/{p=1} p && /^name = /{gsub(/"/, "", $3); print $3; exit}' "$src")"
    {
        if [[ "$variant" == momentum ]]; then
            # The momentum design has its own weights (defaults); no [[reduced]].
            sed -e "s|^urdf = .*|urdf = \"$urdf\"|" -e 's/^kind = "lqr"/kind = "lqr-momentum"/' -e '/^q_pos =/d' -e '/^q_vel =/d' \
                -e '/^\[\[reduced\]\]/,$d' "$src"
        else
            sed -e "s|^urdf = .*|urdf = \"$urdf\"|" "$src"
            if ! grep -q '^\[\[reduced\]\]' "$src"; then
                printf '\n[[reduced]]\nname = "k2"\npose = "%s"\nk = 2\n' "$first_pose"
                printf '\n[[reduced]]\nname = "k5"\npose = "%s"\nk = 5\n' "$first_pose"
            fi
        fi
    } >"$dst"
    echo "$dst"
}

# module ROBOT VARIANT SCALAR: generates it (if its config changed); prints the module path.
module() {
    local cfg dir
    cfg="$(config "$1" "$2")" || exit 1
    dir="$OUT/modules/$1-$2-$3"
    if [[ ! -f "$dir/src/dynamics.rs" || "$cfg" -nt "$dir/src/dynamics.rs" || "$TAUFORGE" -nt "$dir/src/dynamics.rs" ]]; then
        rm -rf "$dir"
        "$TAUFORGE" generate "$cfg" --out "$dir" --scalar "$3" --name "tick_$1_$2" >"$dir.log" 2>&1 ||
            { tail -n 20 "$dir.log" >&2; die "tauforge generate $cfg --scalar $3 failed (log: $dir.log)"; }
    fi
    echo "$dir/src/dynamics.rs"
}

scalar_of() { [[ "$1" == cortex-m7 ]] && echo f64 || echo f32; }
rustflags_of() {
    if [[ "$1" == cortex-m7 ]]; then echo "-C link-arg=-Tlink.x -C target-cpu=cortex-m7"; else echo "-C link-arg=-Tlink.x"; fi
}

# sym_addr ELF NAME: the symbol's value as 0x…
# (awk reads to the end rather than `exit`: under pipefail an early exit
# would kill nm with SIGPIPE and fail the script.)
sym_addr() { "$NM" "$1" | awk -v n="$2" '$3 == n && !f { print "0x" $1; f = 1 }'; }

# code_sizes ELF: per tick_KIND function of the firmware, "KIND BYTES": the
# sizes of every function reachable from it by direct calls and tail calls
# (read from the disassembly), shared callees (libm, the runtime) included.
code_sizes() {
    "$OBJDUMP" -d --no-show-raw-insn "$1" | awk -v nm_out=<("$NM" --print-size --radix=d "$1") '
        function norm(h) { sub(/^0x/, "", h); sub(/^0+/, "", h); return h }
        BEGIN {
            while ((getline line < nm_out) > 0) {
                n = split(line, f, " ")
                if (n >= 4 && f[3] ~ /^[tT]$/) { a = sprintf("%x", f[1] + 0); size[a] = f[2] + 0; name[a] = f[4] }
            }
        }
        /^[0-9a-f]+ <.*>:$/ { cur = norm($1); next }
        cur != "" && $2 ~ /^b/ && $3 ~ /^0x[0-9a-f]+$/ && $4 ~ /^</ && $4 !~ /\+0x/ { edge[cur] = edge[cur] " " norm($3) }
        END {
            for (a in name) {
                if (name[a] !~ /^_ZN18tauforge_tick_cost[0-9]+tick_/) continue
                kind = name[a]; sub(/^_ZN18tauforge_tick_cost[0-9]+tick_/, "", kind); sub(/17h[0-9a-f]+E$/, "", kind)
                if (kind == "empty") continue
                if (kind == "lqr_id") kind = "lqr+inverse_dynamics"
                if (kind == "lqr_momentum") kind = "lqr-momentum"
                split("", seen); todo[1] = a; nt = 1; seen[a] = 1; total = 0
                while (nt > 0) {
                    x = todo[nt--]; total += size[x]
                    m = split(edge[x], to, " ")
                    for (i = 1; i <= m; i++) if (!(to[i] in seen)) { seen[to[i]] = 1; todo[++nt] = to[i] }
                }
                print kind, total
            }
        }'
}

results="$OUT/results.tsv"
: >"$results"
memory="$OUT/memory.tsv"
: >"$memory"
for robot in "${robots[@]}"; do
    for board in "${BOARDS[@]}"; do
        scalar="$(scalar_of "$board")"
        echo "== tick-cost: $robot on $board ($scalar) ==" >&2
        mod="$(module "$robot" lqr "$scalar")" || exit 1
        mom="$(module "$robot" momentum "$scalar")" || exit 1
        tdir="$OUT/firmware-$board"
        (cd "$TARGETS_DIR/tick-cost" &&
            TICK_MODULE="$mod" TICK_MODULE_MOMENTUM="$mom" TICK_MEMORY="$TARGETS_DIR/$board/memory.x" \
                RUSTFLAGS="$(rustflags_of "$board")" CARGO_TARGET_DIR="$tdir" nice cargo build --release -q) ||
            die "firmware build failed ($robot, $board)"
        elf="$OUT/$robot-$board.elf"
        cp "$tdir/thumbv7em-none-eabihf/release/tauforge-tick-cost" "$elf"
        begin="$(sym_addr "$elf" tf_mark_begin)"
        end="$(sym_addr "$elf" tf_mark_end)"
        [[ -n "$begin" && -n "$end" ]] || die "$elf has no tf_mark_begin/tf_mark_end"
        # The law's K·x (apply_law, when kept out of line) is counted apart.
        range="$("$NM" --print-size --radix=d "$elf" | awk '$3 ~ /^[tT]$/ && $4 ~ /apply_law/ && !f { printf ",range=0x%x-0x%x", $1, $1 + $2; f = 1 }')"
        read -r -a qemu <<<"$(runner "$TARGETS_DIR/$board")"
        run="$OUT/runs/$robot-$board"
        timeout 300 "${qemu[@]}" "$elf" -plugin "$PLUGIN,begin=$begin,end=$end,out=$run.counts$range" \
            </dev/null >"$run.out" || die "QEMU run failed ($robot, $board): see $run.out"
        [[ "$(tail -n1 "$run.out")" == done ]] || die "$run.out does not end with done"
        n_ticks="$(grep -c '^tick ' "$run.out" || true)"
        # The states have no faults: a tick that stops early (safe torque off,
        # an error) would run fewer instructions and pass the bound.
        bad="$(awk '$1 == "tick" && $2 != "empty" && $4 != 0 && $4 != 1 && n++ < 3' "$run.out")"
        [[ -z "$bad" ]] || die "ticks with a fault status (not 0 ok / 1 saturated) in $run.out: $bad"
        n_counts="$(wc -l <"$run.counts")"
        [[ "$n_ticks" -eq "$n_counts" ]] || die "$n_ticks tick lines but $n_counts counts ($run.*)"
        # One row per call: robot board scalar kind case status stack
        # instructions multiply-adds instructions-in-apply_law.
        paste -d' ' <(grep '^tick ' "$run.out") "$run.counts" | awk -v r="$robot" -v b="$board" -v s="$scalar" '
            $2 == "empty" { base = $7; next }
            { printf "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%d\t%d\t%s\n", r, b, s, $2, $3, $4, $5, $7 - base, $6, ($8 == "" ? "-" : $8) }' >>"$results"
        # Memory: sections of the whole firmware, and per kind its tick
        # function (code inlined into it) and the constants it reads.
        "$SIZE" -A "$elf" | awk -v r="$robot" -v b="$board" '
            $1 == ".text" || $1 == ".rodata" || $1 == ".data" || $1 == ".bss" { printf "%s\t%s\tsection\t%s\t%d\n", r, b, $1, $2 }' >>"$memory"
        code_sizes "$elf" | awk -v r="$robot" -v b="$board" '{ printf "%s\t%s\tcode\t%s\t%d\n", r, b, $1, $2 }' >>"$memory"
        awk -v r="$robot" -v b="$board" '$1 == "data" { printf "%s\t%s\tdata\t%s\t%d\n", r, b, $2, $3 }' "$run.out" >>"$memory"
    done
done

# Summary per (robot, board, kind): calls, median and worst instructions,
# worst stack.
summary="$OUT/summary.tsv"
sort -t$'\t' -k1,1 -k2,2 -k4,4 -k8,8n "$results" | awk -F'\t' '
    function flush() {
        if (key == "") return
        m = (n % 2) ? v[(n + 1) / 2] : int((v[n / 2] + v[n / 2 + 1]) / 2)
        printf "%s\t%d\t%d\t%d\t%d\t%s\n", key, n, m, v[n], st, (macs > 0 && law != "") ? sprintf("%.2f", law / macs) : "–"
    }
    { k = $1 "\t" $2 "\t" $3 "\t" $4
      if (k != key) { flush(); key = k; n = 0; st = 0; macs = 0; law = "" }
      v[++n] = $8; if ($7 > st) st = $7
      if ($4 == "lqr" && $9 > 0 && $10 != "-") { macs += $9; law += $10 } }
    END { flush() }' >"$summary"

# The table (markdown).
table="$OUT/table.md"
{
    echo "| robot | board | scalar | kind | calls | instructions, median | worst | K·x: instructions per multiply-add | stack, worst (B) | code (B) | constants (B) |"
    echo "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|"
    awk -F'\t' 'NR == FNR { if ($3 == "code") code[$1 "\t" $2 "\t" $4] = $5; if ($3 == "data") data[$1 "\t" $2 "\t" $4] = $5; next }
        { k = $1 "\t" $2 "\t" $4; c = (k in code) ? code[k] : "–"; d = (k in data) ? data[k] : "–"
          if ($4 == "lqr+inverse_dynamics") d = data[$1 "\t" $2 "\tlqr"]
          printf "| %s | %s | %s | %s | %d | %d | %d | %s | %d | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7, $9, $8, c, d }' \
        "$memory" "$summary"
    echo
    echo "| robot | board | .text (B) | .rodata (B) | flash = .text + .rodata (B) | static RAM = .data + .bss (B) |"
    echo "|---|---|---:|---:|---:|---:|"
    awk -F'\t' '$3 == "section" { s[$1 "\t" $2, $4] = $5; if (!(($1 "\t" $2) in seen)) { seen[$1 "\t" $2] = 1; order[++n] = $1 "\t" $2 } }
        END { for (i = 1; i <= n; i++) { k = order[i]; split(k, p, "\t")
              printf "| %s | %s | %d | %d | %d | %d |\n", p[1], p[2], s[k, ".text"], s[k, ".rodata"], s[k, ".text"] + s[k, ".rodata"], s[k, ".data"] + s[k, ".bss"] } }' "$memory"
} >"$table"
cat "$table"

# The baseline: robot board kind median worst.
current="$OUT/baseline.current"
awk -F'\t' '{ printf "%s %s %s %d %d\n", $1, $2, $4, $6, $7 }' "$summary" >"$current"
if [[ $update -eq 1 ]]; then
    {
        echo "# targets/tick-cost.sh --update-baseline: robot board kind median worst (instructions per tick)"
        # Rows of robots not run this time are kept.
        if [[ -f "$BASELINE" ]]; then
            awk 'NR == FNR { run[$1] = 1; next } !/^#/ && !($1 in run)' "$current" "$BASELINE"
        fi
        cat "$current"
    } >"$BASELINE.new"
    mv "$BASELINE.new" "$BASELINE"
    echo "tick-cost: baseline written to $BASELINE" >&2
fi
passed=0
failed=0
while read -r robot board kind median worst; do
    line="$(awk -v r="$robot" -v b="$board" -v k="$kind" '$1 == r && $2 == b && $3 == k' "$BASELINE" 2>/dev/null)"
    if [[ -z "$line" ]]; then
        echo "FAILED: $robot $board $kind: not in $BASELINE (run with --update-baseline)" >&2
        failed=$((failed + 1))
        continue
    fi
    read -r _ _ _ bmed bworst <<<"$line"
    if awk -v a="$median" -v b="$bmed" -v c="$worst" -v d="$bworst" -v t="$TOLERANCE" \
        'BEGIN { exit !(a <= b * (1 + t) && c <= d * (1 + t)) }'; then
        passed=$((passed + 1))
    else
        echo "FAILED: $robot $board $kind: median $median worst $worst > baseline $bmed $bworst + 2 %" >&2
        failed=$((failed + 1))
    fi
done <"$current"
# A baseline row of a robot run here that this run did not produce (a kind
# that disappeared) fails too, and so does a run that compared nothing.
while read -r robot board kind _ _; do
    if ! awk -v r="$robot" -v b="$board" -v k="$kind" '$1 == r && $2 == b && $3 == k { f = 1 } END { exit !f }' "$current"; then
        echo "FAILED: $robot $board $kind: in $BASELINE but not measured" >&2
        failed=$((failed + 1))
    fi
done < <(awk 'NR == FNR { run[$1] = 1; next } !/^#/ && ($1 in run)' "$current" "$BASELINE")
echo "tick-cost: $passed passed, $failed failed"
[[ $passed -gt 0 ]] || die "no tick was compared with the baseline"
[[ $failed -eq 0 ]]
