"""Our TD3 and SAC against PyTorch peers written to the same algorithm and shapes, on one
thread each, trials interleaved in one run (`just bench-peers`).

    python bench/peers/compare.py --c2hrl target/release/c2hrl [--trials 5] [--updates 1000]

Per trial and method, one process of each side, in alternating order: `c2hrl bench learner`
(TD3 repo2019: 256-256, batch 256; SAC spinup2020: 256-256, batch 100) and bench/peers/peer.py
(a CleanRL-style TD3, a SpinningUp-style SAC). Each times gradient updates on a memory of
5,000 random Hopper transitions, then the training loop past warm-up (act, step, store, train
on the method's schedule). Medians over the trials, and their ratio ours / PyTorch.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
# Our preset at the peer's shapes, for each method.
PRESETS = {"td3": "repo2019", "sac": "spinup2020"}
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "RAYON_NUM_THREADS": "1"}


def run_json(command):
    environment = dict(os.environ, **ONE_THREAD)
    done = subprocess.run(command, capture_output=True, text=True, env=environment, check=False)
    if done.returncode != 0:
        sys.exit(f"bench-peers: error: {' '.join(command)} failed ({done.returncode}):\n{done.stderr}")
    for line in reversed(done.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    sys.exit(f"bench-peers: error: {' '.join(command)} printed no JSON line:\n{done.stdout}")


def checked(result, command, **expected):
    """The side ran what was asked: its method, preset, task and thread count."""
    wrong = {k: (result.get(k), v) for k, v in expected.items() if result.get(k) != v}
    if wrong:
        sys.exit(f"bench-peers: error: {' '.join(command)} ran {wrong} (got, asked)")
    return result


def ours(c2hrl, method, task, updates):
    command = [c2hrl, "bench", "learner", "--method", method, "--preset", PRESETS[method],
               "--task", task, "--updates", str(updates), "--trials", "1", "--json"]
    return checked(run_json(command), command, method=method, preset=PRESETS[method], task=task)


def peer(script, method, task, updates, seed):
    # The peer's seed is the trial's; ours is fixed (`bench learner` seeds its streams with 0).
    # Either way a seed only picks the random transitions and weights, not the work timed.
    command = [sys.executable, script, "--method", method,
               "--task", task, "--updates", str(updates), "--seed", str(seed)]
    return checked(run_json(command), command, method=method, task=task, threads=1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--c2hrl", required=True, help="the c2hrl binary (a release build)")
    parser.add_argument("--task", default="hopper", choices=["hopper", "walker2d"])
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--updates", type=int, default=1000)
    parser.add_argument("--methods", default="td3,sac")
    parser.add_argument("--peer", default=os.path.join(HERE, "peer.py"),
                        help="the peer's script (default: the PyTorch peers beside this file)")
    args = parser.parse_args()
    methods = [m for m in args.methods.split(",") if m]
    unknown = [m for m in methods if m not in PRESETS]
    if not methods or unknown or args.trials <= 0 or args.updates <= 0:
        parser.error(f"--methods must name some of {sorted(PRESETS)}, and --trials and --updates be positive")
    if not (os.path.isfile(args.c2hrl) and os.access(args.c2hrl, os.X_OK)):
        parser.error(f"--c2hrl {args.c2hrl}: no such executable (build it with cargo build --release)")
    if not os.path.isfile(args.peer):
        parser.error(f"--peer {args.peer}: no such script")

    rates = {(m, side): [] for m in methods for side in ("ours", "pytorch")}
    gemm, versions = [], set()
    for trial in range(args.trials):
        for method in methods:
            order = ["ours", "pytorch"] if trial % 2 == 0 else ["pytorch", "ours"]
            for side in order:
                if side == "ours":
                    result = ours(args.c2hrl, method, args.task, args.updates)
                    gemm.append(result["gemm_gflops"])
                else:
                    result = peer(args.peer, method, args.task, args.updates, trial)
                    versions.add(result["torch"])
                rates[(method, side)].append(result)
                print(f"  trial {trial + 1}/{args.trials} {method} {side:>7}: "
                      f"{result['updates_per_sec']:8.1f} updates/s, {result['env_steps_per_sec']:8.1f} env steps/s",
                      flush=True)

    print(f"\n{args.task}, one thread each, {args.trials} interleaved trials of {args.updates} updates "
          f"and {args.updates} loop steps, medians (PyTorch {', '.join(sorted(versions))}; "
          f"this CPU's GEMM, 256^3 f32 on faer: {statistics.median(gemm):.1f} GFLOP/s)")
    print(f"  {'method':<18} {'measure':<12} {'ours':>10} {'PyTorch':>10} {'ratio':>7}   per trial: median (min-max)")
    for method in methods:
        for key, label in (("updates_per_sec", "updates/s"), ("env_steps_per_sec", "env steps/s")):
            mine = [r[key] for r in rates[(method, "ours")]]
            theirs = [r[key] for r in rates[(method, "pytorch")]]
            # Each trial's two sides ran back to back, so their ratio cancels the machine's drift.
            paired = [a / b for a, b in zip(mine, theirs)]
            ratio = statistics.median(mine) / statistics.median(theirs)
            name = f"{method} {PRESETS[method]}"
            print(f"  {name:<18} {label:<12} {statistics.median(mine):10.1f} {statistics.median(theirs):10.1f} "
                  f"{ratio:6.2f}x   {statistics.median(paired):.2f}x ({min(paired):.2f}-{max(paired):.2f}x, n {len(paired)})")


if __name__ == "__main__":
    main()
