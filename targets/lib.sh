# Helpers shared by the targets/*.sh scripts (sourced, not run).

TARGETS_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

# The firmware crates, in the order the scripts run them.
FIRMWARES=(cortex-m4f cortex-m7)

# crate_dir NAME_OR_PATH: absolute directory of a crate under targets/.
crate_dir() {
    local c="${1%/}"
    c="${c##*/}"
    if [[ ! -f "$TARGETS_DIR/$c/Cargo.toml" ]]; then
        echo "error: no crate targets/$c (have: ${FIRMWARES[*]})" >&2
        return 2
    fi
    echo "$TARGETS_DIR/$c"
}

# package_name DIR: the [package] name from DIR/Cargo.toml (the bin's name).
package_name() {
    sed -n 's/^name = "\(.*\)"$/\1/p' "$1/Cargo.toml" | head -n1
}

# build_target DIR: the target triple from DIR/.cargo/config.toml.
build_target() {
    sed -n 's/^target = "\(.*\)"$/\1/p' "$1/.cargo/config.toml" | head -n1
}

# runner DIR: the QEMU command line from DIR/.cargo/config.toml (one source of truth).
runner() {
    sed -n 's/^runner = "\(.*\)"$/\1/p' "$1/.cargo/config.toml" | awk 'NR == 1'
}

# llvm_tool NAME: path of an llvm-tools binary (rustup component llvm-tools).
llvm_tool() {
    local host
    host="$(rustc -vV | sed -n 's/^host: //p')"
    local p
    p="$(rustc --print sysroot)/lib/rustlib/$host/bin/$1"
    if [[ ! -x "$p" ]]; then
        echo "error: $p missing: run 'rustup component add llvm-tools'" >&2
        return 2
    fi
    echo "$p"
}

# build_firmware DIR [CARGO ARGS...]: release build; prints the ELF path.
# Extra args (e.g. --features X --target-dir D) go to cargo; the ELF path
# follows --target-dir when given, else CARGO_TARGET_DIR, else DIR/target.
build_firmware() {
    local dir="$1"
    shift
    local tdir="${CARGO_TARGET_DIR:-$dir/target}"
    local args=("$@") i
    for ((i = 0; i < ${#args[@]}; i++)); do
        if [[ "${args[$i]}" == --target-dir ]]; then tdir="${args[$((i + 1))]}"; fi
    done
    [[ "$tdir" = /* ]] || tdir="$dir/$tdir"
    (cd "$dir" && cargo build --release "$@" >&2) || return 1
    echo "$tdir/$(build_target "$dir")/release/$(package_name "$dir")"
}
