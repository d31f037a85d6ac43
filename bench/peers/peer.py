"""One trial of a PyTorch peer on one thread; prints its rates as one JSON line.

    python bench/peers/peer.py --method td3 --task hopper --updates 1000 --seed 0
"""

import argparse
import json
import os
import sys
import warnings

# One thread, set before torch starts its pools.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import torch  # noqa: E402

# Gymnasium 1.x marks the v4 tasks out of date; v4 is what our tasks reproduce.
warnings.filterwarnings("ignore", message=".*is out of date.*")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402
from sac import Sac  # noqa: E402
from td3 import Td3  # noqa: E402

AGENTS = {"td3": Td3, "sac": Sac}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", choices=sorted(AGENTS), required=True)
    parser.add_argument("--task", default="hopper", choices=["hopper", "walker2d"])
    parser.add_argument("--updates", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.updates <= 0:
        parser.error("--updates must be positive")

    common.one_thread()
    env, agent, memory = common.prepare(AGENTS[args.method], args.task, args.seed, 2 * args.updates)
    updates_per_sec, env_steps_per_sec = common.measure(agent, env, memory, args.updates)
    print(json.dumps({
        "side": "pytorch",
        "method": args.method,
        "task": args.task,
        "updates": args.updates,
        "updates_per_sec": updates_per_sec,
        "env_steps_per_sec": env_steps_per_sec,
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
    }))


if __name__ == "__main__":
    main()
