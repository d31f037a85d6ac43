# c2hrl: the verbs users type. `just --list` shows them.
# Every recipe that builds or runs does its own setup first (idempotent, ~20 ms when done).

set shell := ["bash", "-euo", "pipefail", "-c"]

# List the recipes.
default:
    @just --list

# Install what the project needs: libmujoco-dev, the six MuJoCo models, just.
[group('setup')]
setup:
    bash scripts/setup.sh

# Main job (for now): load every task, run random-policy episodes, print dims and returns.
[group('run')]
demo episodes="2" seed="0": setup
    cargo run --release --quiet -- demo --episodes {{episodes}} --seed {{seed}}

# The tasks with their dimensions, bounds and dt.
[group('run')]
env-list: setup
    cargo run --release --quiet -- env list

# Replay Gymnasium's reference rollouts through our tasks and compare every column.
[group('test')]
conformance dir="tests/data/conformance": setup
    cargo run --release --quiet -- env conformance {{dir}}

# Everything CI checks: formatting, lints, the whole test suite (optimised).
[group('test')]
test: setup
    cargo fmt --all --check
    cargo clippy --workspace --all-targets --quiet -- -D warnings
    cargo test --workspace

# Environment throughput against a bare mj_step loop (figures go to reports/benchmarks.md).
[group('bench')]
bench-env task="" steps="10000" trials="5": setup
    cargo run --release --quiet -- bench env {{ if task == "" { "" } else { "--task " + task } }} --steps {{steps}} --trials {{trials}}

# All benchmarks.
[group('bench')]
bench: bench-env bench-learner

# Regenerate the committed MuJoCo FFI bindings (needs Debian's bindgen and libclang-dev).
[group('dev')]
bindings:
    bash scripts/gen-mujoco-bindings.sh

# TD3 and SAC on Hopper, 100k steps x seeds 0-2 (about 25 min on 2 cores); curves, logs and
# a summary in reports/learning-benchmark/.
[group('bench')]
bench-learning steps="100000" task="hopper": setup
    bash scripts/learning-benchmark.sh {{steps}} {{task}}

# Learner throughput (updates/s, GFLOP/s against this CPU's GEMM rate) for both methods.
[group('bench')]
bench-learner: setup
    cargo build --release --quiet
    for args in "td3" "td3 --preset repo2019" "sac" "sac --preset spinup2020"; do \
      target/release/c2hrl bench learner --method $args --updates 500 --trials 5; done

# Every method on two tasks for 3,000 steps, all cells in parallel (a few minutes).
[group('run')]
smoke jobs="2": setup
    cargo run --release --quiet -- run experiments/smoke.toml --jobs {{jobs}} --out runs
    cargo run --release --quiet -- status experiments/smoke.toml --out runs
