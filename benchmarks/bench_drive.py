"""Issue 12's targets, measured by the drive simulation (printed figures, nothing asserted).

    /usr/bin/python3 benchmarks/bench_drive.py [--steps K] [--only STEM ...] [--backlash MM]

For every example, and the optimiser's zero-sliding pairs for θ0 = 0°, 60°, 90°, 120° (θ1 and
m1 free, found by ``core.optimize``): builds both wheels, runs ``model.drive.drive`` with K steps
(default 24) and prints, per design, the build and drive times and the figures against the
targets:

- positive drive at every position in both senses;
- backlash with backlash = 0: ≤ 0.5 mrad of the driven wheel (with --backlash: the measured
  one against the design's β);
- interference ≤ 1e-3 mm³ at every nominal position;
- largest instant ratio error ≤ 0.05 % forward and reverse, error of the mean ≤ 0.01 %;
- contact within 10 µm of the analytic meshing point where |σ| ≤ 0.005;
- the drive check ≤ 60 s, K = 24, both senses.
"""
import argparse
import glob
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.append(os.environ.get("PATH_TO_FREECAD_LIBDIR", "/usr/lib/freecad-python3/lib"))

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad.linegear.core import from_design, load_design  # noqa: E402
from freecad.linegear.core import optimize as opt  # noqa: E402
from freecad.linegear.model import drive as dr  # noqa: E402
from freecad.linegear.model import shapes  # noqa: E402


def zero_sliding_pairs():
    """The optimiser's pairs of minimal max |σ| for θ0 = 0°, 60°, 90°, 120° (θ1 and m1 free;
    θ0 = 0: m2 free, θ1 = 0)."""
    bases = {
        0: {"shaft_angle": 0.0, "ratio": 2.0, "teeth": 3, "m1": 8.0, "n1": 3.0, "m2": 15.0,
            "height": 12.0},
        60: {"shaft_angle": 60.0, "ratio": 3.0, "teeth": 2, "m1": 5.0, "n1": 3.0,
             "cone_angle": 20.0, "m2": 15.0, "height": 10.0},
        90: {"shaft_angle": 90.0, "ratio": 8.0, "teeth": 2, "m1": 1.8, "n1": 4.0,
             "cone_angle": 5.0, "m2": 12.0, "height": 16.0},
        120: {"shaft_angle": 120.0, "ratio": 4.0, "teeth": 2, "m1": 4.0, "n1": 3.0,
              "cone_angle": 25.0, "m2": 20.0, "height": 12.0},
    }
    out = []
    for theta0, pair in bases.items():
        p = from_design({"name": f"zero sliding θ0 = {theta0}°", "pair": pair})
        free = ["m2"] if theta0 == 0 else ["cone_angle", "m1"]
        res = opt.optimize(p, free, keep_height=True)
        out.append(res.after.replace(name=f"zero sliding θ0 = {theta0}°"))
    return out


def contact_near_zero_sliding(res, limit=0.005):
    """(largest distance from the analytic meshing point to the touch, measured on the B-rep
    (``model.drive``'s exact contact), over the positions and senses whose carrying meshing
    point lies where |σ| ≤ limit — per position the meshing point nearest its touch (other
    tooth pairs of a contact ratio > 1 rest a fraction of a µm apart), None if none —; the
    number of such positions where no touch was found on the B-rep; the largest gap [mm] at
    the meshing point itself (its nearest foot on the driven flank, to the driving solid)
    at those positions and at the worst one, against the touch level there: where the
    flanks conform, a gap at M a hundredth of a µm above the touch level puts the first
    point at the level tens of µm away, or nowhere)."""
    worst, missing, gap_missing, gap_worst = None, 0, None, None
    for r in res["rows"]:
        for name in ("forward", "reverse"):
            c = r[f"contact_{name}"]
            places = [e for e in c.get("places", []) if e["sigma"] <= limit]
            found = [e for e in places if "offset_mm" in e]
            if found:
                best = min(found, key=lambda e: e["offset_mm"])
                if worst is None or best["offset_mm"] > worst:
                    worst = best["offset_mm"]
                    gap_worst = (best.get("gap_at_foot_mm"), c.get("touch_level_mm"))
            elif places:
                missing += 1              # a carrying meshing point there, no touch found
                g = min(e.get("gap_at_foot_mm", float("inf")) for e in places)
                gap_missing = g if gap_missing is None else max(gap_missing, g)
    return worst, missing, gap_missing, gap_worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=24)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--backlash", type=float, default=None, help="normal backlash [mm]")
    args = ap.parse_args()
    designs = [load_design(f) for f in sorted(glob.glob(os.path.join(ROOT, "examples", "*.toml")))]
    designs += zero_sliding_pairs()
    if args.only:
        designs = [p for p in designs if any(o in p.name for o in args.only)]
    print(f"drive check, K = {args.steps}; targets: backlash ≤ 0.5 mrad, V∩ ≤ 1e-3 mm³, "
          "instant ratio error ≤ 0.05 %, mean ≤ 0.01 %, contact ≤ 10 µm where |σ| ≤ 0.005, "
          "≤ 60 s")
    for p in designs:
        if args.backlash is not None:
            p = p.replace(backlash=args.backlash)
        t0 = time.perf_counter()
        try:
            wheels = {j: shapes.build_wheel(p, j) for j in (1, 2)}
        except Exception as e:                      # a build failure is a figure too
            print(f"\n{p.name}: build failed: {e}")
            continue
        build = time.perf_counter() - t0
        res = dr.drive(p, args.steps, wheels=wheels, confirm=True)
        f, r = res["forward"], res["reverse"]
        near, missing, gap_missing, gap_worst = contact_near_zero_sliding(res)

        def pct(v):
            return "-" if v is None else f"{100 * v:.4f} %"
        print(f"\n{p.name}: max |σ| {res['sigma_absmax']:.4f}; build {build:.1f} s, drive "
              f"{res['seconds']:.1f} s (samples {res['sample_seconds']:.1f} s)")
        print(f"  {res['verdict']}")
        print(f"  backlash {1e3 * res['backlash_min']:.4f} … {1e3 * res['backlash_max']:.4f} "
              f"mrad (design β {1e3 * p.backlash_angle:.4f} mrad); interference "
              f"{res['interference_max']:.2e} mm³; penetration "
              f"{1e3 * res['penetration_max']:.3f} µm")
        print(f"  forward: mean {f['mean']:.6f}, error of the mean {pct(f['mean_rel_error'])}, "
              f"largest {pct(f['max_rel_error'])}; reverse: mean {r['mean']:.6f}, "
              f"{pct(r['mean_rel_error'])}, {pct(r['max_rel_error'])}")
        off = res["contact_offset_max"]
        def um(v):
            return "-" if v is None else f"≤ {1e3 * v:.2f} µm"
        print(f"  contact from the meshing point: {um(off['forward'])} forward, "
              f"{um(off['reverse'])} reverse (B-rep, or the samples where no walk on the B-rep "
              f"reached the touch); where |σ| ≤ 0.005 (B-rep): {um(near)}"
              + (f" (gap at M there {1e3 * gap_worst[0]:.3f} µm, touch level "
                 f"{1e3 * gap_worst[1]:.3f} µm)" if gap_worst and None not in gap_worst else "")
              + (f", no touch found at {missing} position(s) (gap at M at most "
                 f"{1e3 * gap_missing:.3f} µm)" if missing else ""))
        d = res["confirm"]["drive_test"]
        print(f"  B-rep drive test ±{d['turn']:.4f} rad: {d['volume_ahead']:.3g} / "
              f"{d['volume_behind']:.3g} mm³")


if __name__ == "__main__":
    main()
