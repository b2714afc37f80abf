"""Run time of the sliding-rate optimiser per objective (printed figures, no assertions).

    /usr/bin/python3 benchmarks/bench_optimize.py
"""
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from freecad.linegear.core import load_design, read_design          # noqa: E402
from freecad.linegear.core.optimize import optimize                  # noqa: E402

CASES = [
    ("table1_no1.toml", ["cone_angle", "m1"]),
    ("table1_no1.toml", ["m2"]),
    ("intersecting_60deg.toml", ["cone_angle", "m2"]),
    ("intersecting_120deg.toml", ["cone_angle", "m1", "n1"]),
    ("table1_no2.toml", ["cone_angle", "m1", "n1", "m2", "t_start", "height"]),
]
RUNS = [("max", None), ("rms", None), ("target", 0.01)]


def main():
    print(f"{'design':<26}{'free':<40}{'objective':<12}{'time [s]':>9}{'evals':>8}"
          f"{'µs/eval':>9}  max|σ| before → after")
    totals = {}
    for fname, free in CASES:
        path = os.path.join(ROOT, "examples", fname)
        p = load_design(path)
        keep_height = "height" in read_design(path)["pair"]
        for objective, target in RUNS:
            t0 = time.perf_counter()
            try:
                r = optimize(p, free, objective="max" if target else objective, target=target,
                             keep_height=keep_height)
                dt = time.perf_counter() - t0
                tail = (f"{r.evaluations:>8}{1e6 * dt / r.evaluations:>9.0f}  "
                        f"{r.summary_before['absmax']:.4g} → {r.summary_after['absmax']:.3g}")
            except Exception as e:                   # e.g. a target out of reach: timed too
                dt = time.perf_counter() - t0
                tail = f"{'-':>8}{'-':>9}  {type(e).__name__}: {str(e)[:60]}"
            totals[objective] = totals.get(objective, 0.0) + dt
            print(f"{fname:<26}{','.join(free):<40}{objective:<12}{dt:>9.2f}{tail}")
    for objective, dt in totals.items():
        print(f"total {objective}: {dt:.2f} s over {len(CASES)} cases")


if __name__ == "__main__":
    main()
