#!/usr/bin/env bash
# The test command of the README: every test tauforge has, from a fresh
# machine with cargo and python3. Sets up what it needs (the oracle's venv).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

echo "== formatting and lints =="
cargo fmt --all --check
cargo clippy --workspace --all-targets --release -- -D warnings

echo "== oracle venv (Pinocchio, SciPy, example-robot-data) =="
# Configs name pip-installed robots as ${EXAMPLE_ROBOT_DATA}/... (never copied here).
EXAMPLE_ROBOT_DATA="$(bash tests/oracle/run.sh --robots-dir)"
export EXAMPLE_ROBOT_DATA
echo "EXAMPLE_ROBOT_DATA=$EXAMPLE_ROBOT_DATA"

echo "== cargo test (release) =="
cargo test --workspace --release --no-fail-fast

echo "== MuJoCo backend (feature mujoco): clippy, MJCF model test, emitted tick in MuJoCo =="
# libmujoco.so.3.17.0 from the venv's mujoco==3.17.0 wheel (docs/mujoco.md);
# in a subshell, so the link variables stay out of the other stages.
(
    eval "$(bash tests/mujoco/env.sh)"
    cargo clippy -p tauforge-sim -p tauforge-cli --features mujoco --all-targets --release -- -D warnings
    cargo test -p tauforge-sim --features mujoco --release --lib mujoco::
)

echo "== emitted crates: equivalence tests =="
bash tests/emitted.sh

echo "== controllers: SciPy CARE and Pinocchio Φ0/B checks of controller.json =="
bash tests/oracle/run.sh --controller target/emitted/*/controller.json

echo "== boards: Cortex-M4F (f32) and Cortex-M7 (f64) under QEMU =="
bash targets/ci.sh

echo "== boards: instructions, stack and memory of one tick (regression bound 2 %) =="
bash targets/tick-cost.sh

echo "== Pinocchio oracle =="
bash tests/oracle/run.sh

echo "== breadth: example-robot-data CI subset =="
# Shares the emitted crates' target dir, so the engine is not compiled again.
SWEEP_TARGET_DIR="$ROOT/target/emitted/target" bash tests/sweep/run.sh --ci
