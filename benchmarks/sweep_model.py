"""Random sweep of the model: how many generated wheels the fast construction builds (printed
figures, nothing asserted; minutes, so not part of the test suite).

    /usr/bin/python3 benchmarks/sweep_model.py [--seed S] [--seconds T]

Designs are drawn like tests/test_robust_model.py's generated ones (all three curve kinds,
θ0 0–150°, N1 1–3), with N2 up to 24.  Each accepted design's two wheels are built with
``shapes.build_wheel``; the script prints every wheel not built by the fast construction
(with its design, for tests/robust_regressions.json) and the counts: fast, fallback, failed,
and designs the core refused (by rule).
"""
import argparse
import json
import math
import os
import random
import sys
import time
from collections import Counter

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.append(os.environ.get("PATH_TO_FREECAD_LIBDIR", "/usr/lib/freecad-python3/lib"))

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad.linegear.core import DesignError, from_design  # noqa: E402
from freecad.linegear.model import shapes  # noqa: E402


def draw(rng):
    theta0 = rng.choice([0.0, 30.0, 60.0, 90.0, 120.0, 150.0, rng.uniform(0, 150)])
    theta1 = 0.0 if theta0 == 0 else round(rng.random() * theta0, 3)
    n1_teeth = rng.randint(1, 3)
    n2_teeth = rng.randint(max(n1_teeth, 2), 24)
    i = n2_teeth / n1_teeth
    m1 = rng.uniform(2, 12)
    return {"name": "generated", "pair": {
        "shaft_angle": theta0, "cone_angle": theta1, "ratio": i, "teeth": n1_teeth, "m1": m1,
        "n1": rng.uniform(1, 5), "m2": rng.uniform(0.5, 1.5) * i * m1, "t_start": 0.0,
        "t_end": rng.uniform(1.05, 1.6) * 2 * math.pi / n1_teeth}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=300.0, help="time budget (default 300)")
    a = ap.parse_args(argv)
    rng = random.Random(a.seed)
    counts, refused = Counter(), Counter()
    stop = time.time() + a.seconds
    designs = 0
    while time.time() < stop:
        design = draw(rng)
        designs += 1
        try:
            p = from_design(design)
        except DesignError as e:
            refused[e.parameter] += 1
            continue
        for j in (1, 2):
            t = time.perf_counter()
            try:
                ok = shapes.build_wheel(p, j).isValid()
                method = shapes.WHEEL_METHOD[j] if ok else "invalid"
            except RuntimeError:
                method = "failed"
            counts[method] += 1
            if method != "teeth":
                print(f"  wheel {j}: {method} after {time.perf_counter() - t:.1f} s: "
                      f"{json.dumps(design)}", flush=True)
    print(f"model sweep (seed {a.seed}, {a.seconds:g} s): {designs} designs, "
          f"{sum(refused.values())} refused {dict(refused)}; wheels: fast {counts['teeth']}, "
          f"fallback {counts['split']}, failed {counts['failed'] + counts['invalid']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
