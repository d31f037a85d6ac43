"""The PyTorch side's two references, one thread, printed as one JSON line: torch.mm on
256x256 f32 matrices (the 256^3 GEMM rate `c2hrl bench learner` reports for faer) and
Gymnasium's Hopper-v4 stepped with random actions (`c2hrl bench env` times our task layer).

    python bench/peers/probe.py
"""

import json
import os
import statistics
import time
import warnings

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
warnings.filterwarnings("ignore", message=".*is out of date.*")

import torch  # noqa: E402

import common  # noqa: E402


def gemm_gflops(n=256, reps=40, rounds=5):
    a, b = torch.randn(n, n), torch.randn(n, n)
    rates = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(reps):
            torch.mm(a, b)
        rates.append(2 * n**3 * reps / (time.perf_counter() - start) / 1e9)
    return statistics.median(rates)


def task_steps_per_sec(name="hopper", steps=5_000, rounds=3):
    env = common.make_task(name)
    env.reset(seed=0)
    env.action_space.seed(0)
    rates = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
        rates.append(steps / (time.perf_counter() - start))
    return statistics.median(rates)


if __name__ == "__main__":
    common.one_thread()
    print(json.dumps({"torch_gemm_256_gflops": gemm_gflops(), "gymnasium_hopper_steps_per_sec": task_steps_per_sec(),
                      "torch": torch.__version__}))
