#!/usr/bin/env python3
"""Expected values of the rliable cross-check (run by hand, not in CI).

Reads tests/data/rliable/fixture.json, computes with rliable itself the aggregates
(IQM, mean, median, optimality gap), the score-distribution performance profile and the
probability of improvement, each with rliable's stratified-bootstrap 95% percentile interval,
and writes tests/data/rliable/expected.json. The interval endpoints are Monte-Carlo
estimates; their spread is measured by repeating rliable's bootstrap with SEEDS numpy seeds,
and expected.json records the mean endpoint over the seeds and the standard deviation of one
run's endpoint, from which the Rust test (tests/rliable.rs) takes its tolerance.

    python3 -m venv /tmp/rliable && /tmp/rliable/bin/pip install rliable==1.2.0 "pandas<3"   # arch 7.2 fails to import with pandas 3
    /tmp/rliable/bin/python scripts/rliable_expected.py
"""

import json
import pathlib
import platform

import numpy as np
import rliable
from rliable import library as rly
from rliable import metrics

ROOT = pathlib.Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "rliable"
REPS = 50_000
SEEDS = 8


def interval(score_dict, func, reps=REPS):
    """Point estimate, and mean and std over SEEDS seeds of the interval endpoints."""
    lows, highs, point = [], [], None
    for seed in range(SEEDS):
        # rliable's resampling draws from numpy's global generator (np.random.choice).
        np.random.seed(seed)
        points, cis = rly.get_interval_estimates(score_dict, func, reps=reps)
        point = np.asarray(points["x"], dtype=float)
        lows.append(np.asarray(cis["x"][0], dtype=float))
        highs.append(np.asarray(cis["x"][1], dtype=float))
    lows, highs = np.array(lows), np.array(highs)
    return {
        "point": point.tolist(),
        "low": lows.mean(axis=0).tolist(),
        "high": highs.mean(axis=0).tolist(),
        "low_sd": lows.std(axis=0, ddof=1).tolist(),
        "high_sd": highs.std(axis=0, ddof=1).tolist(),
    }


def main():
    fixture = json.loads((DATA / "fixture.json").read_text())
    gamma, taus = fixture["gamma"], np.array(fixture["taus"])
    scores = {name: np.array(m, dtype=float) for name, m in fixture["scores"].items()}
    aggregates = {
        "iqm": lambda x: np.array([metrics.aggregate_iqm(x)]),
        "mean": lambda x: np.array([metrics.aggregate_mean(x)]),
        "median": lambda x: np.array([metrics.aggregate_median(x)]),
        "optimality_gap": lambda x: np.array([metrics.aggregate_optimality_gap(x, gamma)]),
        "profile": lambda x: rly.score_distributions(x, taus),
    }
    expected = {
        "about": "Written by scripts/rliable_expected.py from fixture.json; do not edit by hand.",
        "rliable": rliable.__version__ if hasattr(rliable, "__version__") else "1.2.0",
        "numpy": np.__version__,
        "python": platform.python_version(),
        "reps": REPS,
        "seeds": SEEDS,
        "aggregates": {},
        "improvements": [],
    }
    for name, matrix in scores.items():
        expected["aggregates"][name] = {
            metric: interval({"x": matrix}, func) for metric, func in aggregates.items()
        }
    for x, y in fixture["improvements"]:
        func = lambda a, b: np.array([metrics.probability_of_improvement(a, b)])
        result = interval({"x": [scores[x], scores[y]]}, func, reps=REPS // 5)
        expected["improvements"].append({"x": x, "y": y, **result})
    (DATA / "expected.json").write_text(json.dumps(expected, indent=1) + "\n")
    print(f"wrote {DATA / 'expected.json'}")


if __name__ == "__main__":
    main()
