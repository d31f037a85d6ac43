"""Where a PyTorch peer's update spends its time: `torch.profiler` over 200 updates (after 20
untimed ones) on 5,000 random Hopper transitions, one thread; prints the products' share
(aten::mm and aten::addmm) and the table of operators by self time.

    python bench/peers/profile_peer.py --method td3
"""

import argparse
import os
import sys
import warnings

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
warnings.filterwarnings("ignore", message=".*is out of date.*")

from torch.profiler import ProfilerActivity, profile  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402
from sac import Sac  # noqa: E402
from td3 import Td3  # noqa: E402

PRODUCTS = ("aten::mm", "aten::addmm")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", choices=["td3", "sac"], required=True)
    parser.add_argument("--updates", type=int, default=200)
    args = parser.parse_args()
    common.one_thread()
    _, agent, memory = common.prepare({"td3": Td3, "sac": Sac}[args.method], "hopper", 0)
    for _ in range(common.WARM_UP_UPDATES):
        agent.update(memory.sample(agent.batch_size))
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(args.updates):
            agent.update(memory.sample(agent.batch_size))
    events = prof.key_averages()
    total = sum(e.self_cpu_time_total for e in events)
    products = sum(e.self_cpu_time_total for e in events if e.key in PRODUCTS)
    print(f"{args.method}: {total / 1e3 / args.updates:.2f} ms of self CPU time per update under the profiler; "
          f"products (mm, addmm) {products / 1e3 / args.updates:.2f} ms, {100 * products / total:.0f}%")
    print(events.table(sort_by="self_cpu_time_total", row_limit=14))


if __name__ == "__main__":
    main()
