"""The most an EA cell's generations allow on k threads, from a run's own episode lengths.

Reads a cell folder written by `c2hrl train --method ea ... --out DIR` (its
train_episodes.parquet and ea_generations.parquet), groups the fitness episodes by the
generation they ended in, and replays each generation two ways: every episode to the first
free worker, in order (what one rayon task per episode approaches), and two fixed halves
(what one share per thread gives). Prints the bound on the speed-up each allows.

    python3 scripts/ea_episode_scheduling.py DIR      # needs pyarrow
"""

import heapq
import sys

import pyarrow.parquet as pq


def generations(cell):
    episodes = pq.read_table(f"{cell}/train_episodes.parquet").to_pydict()
    ends = pq.read_table(f"{cell}/ea_generations.parquet").to_pydict()["env_steps"]
    groups, current, g = [], [], 0
    for agent, steps, length in zip(episodes["agent"], episodes["env_steps"], episodes["length"]):
        if agent != "ea":
            continue
        while g < len(ends) and steps > ends[g]:
            groups.append(current)
            current, g = [], g + 1
        current.append(length)
    groups.append(current)
    return [group for group in groups if group]


def first_free_worker(lengths, workers):
    free = [0] * workers
    for length in lengths:
        heapq.heappush(free, heapq.heappop(free) + length)
    return max(free)


def main():
    groups = generations(sys.argv[1])
    total = sum(map(sum, groups))
    print(f"{len(groups)} generations, {sum(map(len, groups))} fitness episodes")
    for workers in (2, 4):
        span = sum(first_free_worker(group, workers) for group in groups)
        print(f"{workers} workers, each episode to the first free one: at most {total / span:.3f}x")
    halves = sum(max(sum(g[: len(g) // 2]), sum(g[len(g) // 2 :])) for g in groups)
    print(f"2 workers, a fixed half of each generation each: at most {total / halves:.3f}x")


if __name__ == "__main__":
    main()
