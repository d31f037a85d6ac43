"""A stand-in for bench/peers/peer.py with fixed rates, so that a test can check the peer
benchmark's driver (bench/peers/compare.py) without PyTorch: it takes peer.py's arguments and
prints peer.py's JSON line, with updates/s = 100 and env steps/s = 50."""

import argparse
import json

parser = argparse.ArgumentParser()
parser.add_argument("--method", required=True)
parser.add_argument("--task", required=True)
parser.add_argument("--updates", type=int, required=True)
parser.add_argument("--seed", type=int, required=True)
args = parser.parse_args()
print(json.dumps({"side": "pytorch", "method": args.method, "task": args.task, "updates": args.updates,
                  "updates_per_sec": 100.0, "env_steps_per_sec": 50.0, "torch": "stub", "threads": 1}))
