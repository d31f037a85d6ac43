#!/usr/bin/env python3
"""Write the per-seed reference curves the fidelity report embeds, from clones of their sources.

    python3 scripts/extract_reference_runs.py TIANSHOU_GIT_DIR TD3_GIT_DIR

Tianshou (thu-ml/tianshou, MIT): examples/mujoco/benchmark/<Task>-v3/<algo>/test_rew_10seeds.csv at
the commit below holds, beside each evaluation's mean and std, one column per seed. The TD3 paper's
repository (sfujim/TD3, MIT): learning_curves/<Task>/TD3_<Task>-v1_<seed>.npy, one float64 array
per seed, an evaluation every 5,000 steps from step 0. The repository's README at that commit
says these are the paper's original results, 201 evaluations (10 episodes each, no
exploration) over 1M steps; the files last changed in its camera-ready commit bc98e62. Its
2018 code evaluated at the first episode end after each 5,000 steps, so an evaluation may
follow up to one episode later than its step. Both are read with `git show`, so a bare
clone will do; only the standard library is used (the .npy header is parsed here).
"""
import ast
import csv
import io
import struct
import subprocess
import sys

TIANSHOU_COMMIT = "39acf2094d96268d92ebb54dcbfc3de76d702567"
TD3_COMMIT = "34770ccdcb51df6f6c7d85c1ba7e40d71b940d16"
TASKS = {"hopper": "Hopper", "walker2d": "Walker2d", "halfcheetah": "HalfCheetah",
         "ant": "Ant", "humanoid": "Humanoid", "swimmer": "Swimmer"}
LAST_STEP = 300_000
OUT = "harness/src/output/report/fidelity/"


def show(git_dir, commit, path):
    return subprocess.run(["git", "--git-dir", git_dir, "show", f"{commit}:{path}"],
                          check=True, capture_output=True).stdout


# The random warm-up each Tianshou script collects before its trainer's step count starts; the
# report reads its curves at budget minus these (harness/src/output/report/fidelity/references.rs).
TIANSHOU_WARM_UP = {"td3": 25_000, "sac": 10_000}


def check_warm_ups(git_dir):
    """The scripts at the pinned commit still default to the warm-ups the report assumes."""
    for algorithm, steps in TIANSHOU_WARM_UP.items():
        script = show(git_dir, TIANSHOU_COMMIT, f"examples/mujoco/mujoco_{algorithm}.py").decode()
        expected = f'parser.add_argument("--start-timesteps", type=int, default={steps})'
        if expected not in script:
            raise SystemExit(f"mujoco_{algorithm}.py no longer defaults --start-timesteps to {steps}")


def tianshou(git_dir):
    check_warm_ups(git_dir)
    rows = []
    for algorithm in ["td3", "sac"]:
        for task, name in TASKS.items():
            text = show(git_dir, TIANSHOU_COMMIT,
                        f"examples/mujoco/benchmark/{name}-v3/{algorithm}/test_rew_10seeds.csv").decode()
            table = list(csv.reader(io.StringIO(text)))
            header, body = table[0], table[1:]
            seeds = [(i, int(h.split("seed_")[1].split("_")[0])) for i, h in enumerate(header)
                     if h.startswith("rew:seed_")]
            if len(seeds) != 10:
                raise SystemExit(f"{task} {algorithm}: {len(seeds)} seed columns, not 10")
            for line in body:
                step = int(float(line[0]))
                if step > LAST_STEP:
                    continue
                for column, seed in seeds:
                    rows.append((algorithm, task, step, seed, line[column]))
    return rows


def npy(data):
    if data[:6] != b"\x93NUMPY":
        raise SystemExit("not a .npy file")
    major = data[6]
    (length,), start = (struct.unpack("<H", data[8:10]), 10) if major == 1 else (struct.unpack("<I", data[8:12]), 12)
    header = ast.literal_eval(data[start:start + length].decode("latin1"))
    if header["descr"] != "<f8" or header["fortran_order"]:
        raise SystemExit(f"unexpected .npy layout: {header}")
    body = data[start + length:]
    return list(struct.unpack(f"<{len(body) // 8}d", body))


def td3_paper(git_dir):
    rows = []
    for task, name in [("hopper", "Hopper"), ("walker2d", "Walker"), ("halfcheetah", "HalfCheetah"), ("ant", "Ant")]:
        file_task = "Walker2d" if name == "Walker" else name
        for seed in range(10):
            curve = npy(show(git_dir, TD3_COMMIT, f"learning_curves/{name}/TD3_{file_task}-v1_{seed}.npy"))
            if len(curve) != 201:
                raise SystemExit(f"{name} seed {seed}: {len(curve)} evaluations, not the README's 201")
            for i, value in enumerate(curve):
                if i * 5000 <= LAST_STEP:
                    rows.append((task, i * 5000, seed, repr(value)))
    return rows


def main():
    tianshou_dir, td3_dir = sys.argv[1:3]
    with open(OUT + "tianshou_runs.csv", "w") as f:
        f.write(f"# Tianshou's MuJoCo benchmark (thu-ml/tianshou, MIT licence): examples/mujoco/benchmark/\n"
                f"# <Task>-v3/<algorithm>/test_rew_10seeds.csv at commit {TIANSHOU_COMMIT}, its per-seed\n"
                f"# columns, rows up to its step {LAST_STEP}; its env_step counts from the end of its random\n"
                f"# warm-up. Written by scripts/extract_reference_runs.py.\n")
        f.write("algorithm,task,step,seed,return\n")
        for row in tianshou(tianshou_dir):
            f.write(",".join(map(str, row)) + "\n")
    with open(OUT + "td3_paper_runs.csv", "w") as f:
        f.write(f"# The TD3 paper's curves (Fujimoto et al. 2018; sfujim/TD3, MIT licence): learning_curves/\n"
                f"# <Task>/TD3_<Task>-v1_<seed>.npy, 10 seeds, an evaluation (10 episodes) every 5,000 steps\n"
                f"# from step 0, rows up to step {LAST_STEP} (gym v1). Written by scripts/extract_reference_runs.py.\n")
        f.write("task,step,seed,return\n")
        for row in td3_paper(td3_dir):
            f.write(",".join(map(str, row)) + "\n")


if __name__ == "__main__":
    main()
