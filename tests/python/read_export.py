"""A real client of c2hrl's data: loads an experiment's export and its raw cell folders with
polars and pandas, the way a user would, and checks them against what `c2hrl report` wrote.

    python read_export.py EXPORT_DIR RESULTS_DIR REPORT_DIR

Run by tests/export.rs in a fresh virtual environment with polars, pandas and pyarrow from
PyPI. Exits non-zero (with the reason) on the first mismatch.
"""

import math
import sys
from pathlib import Path

import pandas as pd
import polars as pl

export, results, report = (Path(p) for p in sys.argv[1:4])
KEYS = ["experiment", "profile", "task", "method", "variant", "seed"]


def check(condition, message):
    if not condition:
        sys.exit(f"client check failed: {message}")


# The README's snippet: a Table 2-style frame from the export.
scores = pl.read_parquet(export / "scores.parquet")
table2 = (
    scores.group_by("task", "method")
    .agg(
        n=pl.len(),
        mean=pl.col("max_average_return").mean(),
        std=pl.col("max_average_return").std(ddof=0),
    )
    .sort("task", "method")
)

# Against the report's own table, row for row.
reported = pl.read_csv(report / "table2.csv").sort("task", "method")
joined = table2.join(reported, on=["task", "method"], how="inner")
check(joined.height == reported.height == table2.height, f"tables do not line up:\n{table2}\n{reported}")
for row in joined.iter_rows(named=True):
    check(row["n"] == row["n_right"], f"{row['task']} {row['method']}: n {row['n']} vs {row['n_right']}")
    check(math.isclose(row["mean"], row["max_average_mean"], rel_tol=1e-12), f"mean differs: {row}")
    check(math.isclose(row["std"], row["max_average_std"], rel_tol=1e-9, abs_tol=1e-9), f"std differs: {row}")

# The report's tidy per-run scores agree with the export's, run by run.
per_run = pl.read_csv(report / "table2-scores.csv")
both = per_run.join(scores, on=["task", "method", "seed"], how="inner", suffix="_export")
check(both.height == per_run.height == scores.height, f"per-run scores do not line up:\n{per_run}")
check((both["max_average_return"] == both["max_average_return_export"]).all(), "max average returns differ")
check(((both["normalised_final"] - (both["final_return"] - both["random_return"])
        / (both["reference_return"] - both["random_return"])).abs() < 1e-12).all(), "normalisation differs")

# Every frame starts with the keys; every cell has a row.
cells = pl.read_parquet(export / "cells.parquet")
check(cells.columns[:6] == KEYS, f"cells columns: {cells.columns}")
check((cells["status"] == "done").all(), f"not every cell is done:\n{cells}")

# One row per evaluation episode, consistent with the raw curve files.
curves = pl.read_parquet(export / "curves.parquet")
check(curves.columns[:6] == KEYS, f"curves columns: {curves.columns}")
raw = pl.scan_parquet(str(results / "**" / "curve.parquet")).collect()
check(raw.columns[:6] == KEYS, f"raw curve files lack their keys: {raw.columns}")
check(curves.height == raw["episode_returns"].list.len().sum(), "curves rows != episodes in the raw files")
means = curves.group_by(KEYS[2:] + ["env_steps"]).agg(pl.col("return").mean())
raw_means = raw.select(KEYS[2:] + ["env_steps", "mean_return"])
both = means.join(raw_means, on=KEYS[2:] + ["env_steps"])
check(both.height == raw.height, "every evaluation of the raw files is in the export")
check(
    ((both["return"] - both["mean_return"]).abs() <= 1e-9 * both["mean_return"].abs().max()).all(),
    "episode returns do not average to the recorded means",
)

# Hive discovery in polars must not disturb the keys stored in the files.
hive = pl.scan_parquet(str(results / "**" / "curve.parquet"), hive_partitioning=True).collect()
check(hive.columns == raw.columns, f"hive_partitioning=True changes the columns: {hive.columns}")

# pandas reads the raw files and the CSV export.
frame = pd.concat(pd.read_parquet(path) for path in sorted(results.glob("**/curve.parquet")))
check(list(frame.columns[:6]) == KEYS and len(frame) == raw.height, f"pandas: {list(frame.columns)}")
csv = pd.read_csv(export / "csv" / "scores.csv")
check(len(csv) == scores.height, "the CSV export has as many scores as the Parquet one")
check(
    all(math.isclose(a, b, rel_tol=0, abs_tol=0) for a, b in zip(csv["max_average_return"], scores["max_average_return"])),
    "CSV floats do not read back to the same doubles",
)

# Training diagnostics: every training episode, in the export and in the cell folders alike.
episodes = pl.read_parquet(export / "train_episodes.parquet")
raw_episodes = pl.scan_parquet(str(results / "**" / "train_episodes.parquet")).collect()
check(episodes.height == raw_episodes.height > 0, "training episodes: export vs cell folders")
updates = pl.read_parquet(export / "updates.parquet")
check(updates.columns[:6] == KEYS and (updates["critic_loss"] >= 0).all(), f"updates: {updates.columns}")

# C2HRL's iterations: one row each, scores spread into columns.
selections = pl.read_parquet(export / "selections.parquet")
check(selections.height > 0 and "score_0" in selections.columns, f"selections: {selections.columns}")

# Saved policies load with safetensors + numpy; the header's layers give every tensor's shape.
import json
from safetensors import safe_open

policies = sorted(results.glob("**/policy.safetensors"))
check(len(policies) == cells.height, f"{len(policies)} policy files for {cells.height} cells")
for path in policies:
    with safe_open(str(path), framework="numpy") as f:
        header = json.loads(f.metadata()["c2hrl"])
        for n, layers in enumerate(header["networks"]):
            for k, layer in enumerate(layers):
                weight = f.get_tensor(f"net{n}.layer{k}.weight")
                check(weight.shape == (layer["outputs"], layer["inputs"]), f"{path}: layer {k} is {weight.shape}")
        check(header["observation_dim"] == header["networks"][0][0]["inputs"], f"{path}: observation size")

print(f"client checks passed: {cells.height} cells, {curves.height} episodes, {selections.height} iterations")
