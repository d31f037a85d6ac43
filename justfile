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

# Profiles: paper (days on a laptop: use a cluster), quick (about 32 min on 2 idle cores), smoke.
# Table 2 from scratch: run the cells not yet complete, report into reports/table2[-profile]/.
[group('reproduce')]
reproduce-table2 profile="paper" jobs="": (_reproduce "table2" profile jobs)

# Table 1 (TD3, SAC and the EA alone on Swimmer, Humanoid, Walker2d; seed 0).
[group('reproduce')]
reproduce-table1 profile="paper" jobs="": (_reproduce "table1" profile jobs)

# Table 3 (C2HRL's resource distribution rate) and its selection timelines.
[group('reproduce')]
reproduce-table3 profile="paper" jobs="": (_reproduce "table3" profile jobs)

# Table 4 (the ablations C2HRL-HM and C2HRL-GC on Walker2d and Hopper).
[group('reproduce')]
reproduce-table4 profile="paper" jobs="": (_reproduce "table4" profile jobs)

alias ablation := reproduce-table4

# The paper's claims at 300k steps (experiments/claims.toml: C2HRL, its ablations, TD3, SAC and
# CERL on Hopper and Walker2d, 5 seeds; about 40 h on 2 cores, CERL's cells last). Resumable,
# and its cells extend: raise total_steps in the file and rerun to continue them to 1M.
[group('reproduce')]
reproduce-claims profile="paper" jobs="": setup
    cargo build --release --quiet
    status=0; for methods in method=c2hrl,method=c2hrl-hm,method=c2hrl-gc,method=td3,method=sac method=cerl; do \
      target/release/c2hrl run experiments/claims.toml --profile {{profile}} --only $methods --yes \
        {{ if jobs == "" { "" } else { "--jobs " + jobs } }} || status=$?; done; \
    target/release/c2hrl report experiments/claims.toml --profile {{profile}} \
      {{ if profile == "paper" { "--dir reports/claims-300k" } else { "" } }}; \
    exit $status

# Hopper, Walker2d, HalfCheetah, 5 seeds, resumable; `c2hrl estimate experiments/fidelity.toml`
# prices it on this machine.
# Our TD3 and SAC presets against published curves at 100k steps, with a verdict per preset and task.
[group('reproduce')]
fidelity profile="paper" jobs="": (_reproduce "fidelity" profile jobs)

# Hopper and HalfCheetah, 5 seeds: TD3 repo2023, and SAC with batch 256 and one update per step after 10k random steps.
# The fidelity run's Tianshou comparisons again, with every setting equal to Tianshou's.
[group('reproduce')]
fidelity-matched profile="paper" jobs="": (_reproduce "fidelity-matched" profile jobs)

# Run an experiment, then report it even if some cells failed (the report names them), and
# exit non-zero if any did. A run its estimate stopped (exit 3: a paper-profile run past a
# day here, which `run` explains) is not reported.
_reproduce experiment profile jobs: setup
    cargo build --release --quiet
    status=0; target/release/c2hrl run experiments/{{experiment}}.toml --profile {{profile}} \
      {{ if jobs == "" { "" } else { "--jobs " + jobs } }} || status=$?; \
    if [ $status -eq 3 ]; then exit 3; fi; \
    target/release/c2hrl report experiments/{{experiment}}.toml --profile {{profile}}; \
    exit $status

# Every evaluation return and C2HRL selection of a fresh run, to the bit, against the golden file.
[group('test')]
regression: setup
    cargo run --release --quiet -- regression experiments/regression.toml --profile short \
      --golden tests/data/regression-golden.jsonl

# The probe (a few updates of each learner, 100 steps of each task, hashed) natively and on an
# emulated Haswell (AVX2+FMA, no AVX-512) must agree; an emulated Nehalem (no AVX2/FMA: another
# class) is shown for contrast. Installs qemu-user if needed.
# The platform contract, checked: the same class gives the same bits.
[group('test')]
check-portability: setup
    command -v qemu-x86_64 >/dev/null || { as_root=$([ "$(id -u)" = 0 ] || echo sudo); \
      $as_root apt-get update -q && $as_root apt-get install -y -q qemu-user; }
    cargo build --release --quiet
    mkdir -p target/portability
    target/release/c2hrl probe | tee target/portability/native.txt
    qemu-x86_64 -cpu Haswell-v4 target/release/c2hrl probe > target/portability/haswell-v4.txt
    qemu-x86_64 -cpu Nehalem target/release/c2hrl probe > target/portability/nehalem.txt || true
    @echo "emulated Nehalem: $(head -1 target/portability/nehalem.txt); $(diff <(tail -n +2 target/portability/native.txt) <(tail -n +2 target/portability/nehalem.txt) >/dev/null && echo 'same hashes' || echo 'hashes differ, as the contract allows for another class')"
    # The class line too: a qemu without AVX2/FMA in its emulator (before 7.2) shows as a
    # different class, not as a bare hash mismatch.
    diff target/portability/native.txt target/portability/haswell-v4.txt \
      && echo "native and emulated Haswell-v4: the same class and every hash equal"

# Only for a change meant to move the numbers; the commit must say which and why.
# Rewrite the regression golden file from a fresh run (see harness/src/output/regression.rs).
[group('dev')]
regression-update: setup
    cargo run --release --quiet -- regression experiments/regression.toml --profile short \
      --golden tests/data/regression-golden.jsonl --update

# Load every task, run random-policy episodes, print dims and returns.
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

# Everything CI checks: formatting, lints, the whole test suite (optimised). Each phase's
# wall time goes to stderr ("test: 412 s for cargo test ..."), so a CI log says where its
# time went; the build is its own phase (--no-run) so that compiling and testing are apart.
[group('test')]
test: setup
    #!/usr/bin/env bash
    set -euo pipefail
    timed() { local start=$SECONDS; "$@"; echo "test: $((SECONDS - start)) s for $*" >&2; }
    timed cargo fmt --all --check
    timed cargo clippy --workspace --all-targets --quiet -- -D warnings
    timed cargo test --workspace --no-run --quiet
    timed cargo test --workspace

# Every kind of report table compiled by pdflatex in a two-column article, its page read back
# (pdftotext) and rendered to PNG (pdftoppm; C2HRL_KEEP_FIGURES=<dir> keeps the pages): no "¿"
# for a ">", no caption with two "Table" labels, nothing overfull or shrunk below 8 pt. Installs
# TeX Live's base and recommended packages and poppler-utils first; `just test` skips the
# check where pdflatex is missing, this recipe fails.
[group('test')]
test-latex:
    bash scripts/setup.sh --latex
    C2HRL_REQUIRE_LATEX=1 cargo test --package harness --test integration report:: -- --nocapture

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

# Curves, logs and a summary go to reports/learning-benchmark/.
# TD3 and SAC on Hopper, 100k steps x seeds 0-2 (about 25 min on 2 cores).
[group('bench')]
bench-learning steps="100000" task="hopper": setup
    bash scripts/learning-benchmark.sh {{steps}} {{task}}

# Learner throughput (updates/s, GFLOP/s against this CPU's GEMM rate) for both methods.
[group('bench')]
bench-learner: setup
    cargo build --release --quiet
    for args in "td3" "td3 --preset repo2019" "sac" "sac --preset spinup2020"; do \
      target/release/c2hrl bench learner --method $args --updates 500 --trials 5; done

# bench/peers/: TD3 repo2019 and SAC spinup2020, one thread each, trials interleaved; PyTorch
# and Gymnasium go into peers-venv in the build's target folder (about 6 GB from PyPI, once).
# Our TD3 and SAC against PyTorch loops of the same algorithms and shapes (about 8 min).
[group('bench')]
bench-peers trials="5" updates="1000": setup
    cargo build --release --quiet --bin c2hrl
    target="${CARGO_TARGET_DIR:-target}" && bash bench/peers/venv.sh "$target/peers-venv" && \
      "$target/peers-venv/bin/python" bench/peers/compare.py --c2hrl "$target/release/c2hrl" \
      --trials {{trials}} --updates {{updates}}

# Every method on two tasks for 3,000 steps, all cells in parallel (a few minutes).
[group('run')]
smoke jobs="2": setup
    cargo run --release --quiet -- run experiments/smoke.toml --jobs {{jobs}} --out runs
    cargo run --release --quiet -- status experiments/smoke.toml --out runs
