#!/usr/bin/env python3
"""Usage: check-tick-no-panic.py OBJDUMP ELF [ROOT]

Proves from the disassembly that the control tick (the TIM2 handler, or
ROOT) cannot reach panicking code: follows every direct call and branch
(bl, blx, b, b<cond>, with .w) from ROOT through the functions it reaches
and fails if one of them is a panic symbol (panic, rust_begin_unwind,
unwrap_failed, expect_failed, *_fail: the patterns of
targets/check-no-panic.sh) or holds an indirect call/jump (blx rN, bx rN
other than lr, ldr/mov pc) whose target the walk cannot see.

targets/check-no-panic.sh checks the whole ELF; it does not pass here
because defmt-rtt links one panic, its reentrancy guard in
_defmt_acquire ("defmt logger taken reentrantly"), reached only from the
logging in init and idle, never from the tick (which does not log).

Self-test: with ROOT = main (which logs) the check must fail.
"""
import re
import subprocess
import sys

FORBIDDEN = re.compile(r"panic|rust_begin_unwind|unwrap_failed|expect_failed|_fail([^a-z]|$)", re.I)
FUNC = re.compile(r"^([0-9a-f]+) <(.*)>:$")
BRANCH = re.compile(r"\tb[a-z]*(?:\.[nw])?\s+0x[0-9a-f]+ <([^>+]*)")
INDIRECT = re.compile(r"\t(?:blx\s+r\d|bx\s+r\d|ldr(?:\.w)?\s+pc|mov\s+pc)")


def main():
    if len(sys.argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    objdump, elf = sys.argv[1], sys.argv[2]
    root = sys.argv[3] if len(sys.argv) == 4 else "TIM2"
    dis = subprocess.run([objdump, "-d", "--demangle", "--no-show-raw-insn", elf],
                         check=True, capture_output=True, text=True).stdout
    calls, indirect, cur = {}, {}, None
    for line in dis.splitlines():
        m = FUNC.match(line)
        if m:
            cur = m.group(2)
            calls.setdefault(cur, set())
            continue
        if cur is None:
            continue
        for target in BRANCH.findall(line):
            if target != cur:
                calls[cur].add(target)
        if INDIRECT.search(line):
            indirect.setdefault(cur, line.strip())
    if root not in calls:
        print(f"FAIL {elf}: no function {root} in the disassembly", file=sys.stderr)
        return 1
    seen, todo = {root}, [root]
    while todo:
        for g in calls.get(todo.pop(), ()):
            if g not in seen:
                seen.add(g)
                todo.append(g)
    bad = sorted(f for f in seen if FORBIDDEN.search(f))
    ind = sorted(f"{f}: {indirect[f]}" for f in seen if f in indirect)
    if bad or ind:
        print(f"FAIL {elf}: from {root}:", file=sys.stderr)
        for f in bad:
            print(f"    panicking code reachable: {f}", file=sys.stderr)
        for f in ind:
            print(f"    indirect call (target unknown): {f}", file=sys.stderr)
        return 1
    print(f"ok   {elf}: {root} reaches {len(seen)} functions, none can panic, no indirect calls")
    return 0


if __name__ == "__main__":
    sys.exit(main())
