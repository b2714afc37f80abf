"""Speed of the export and of the meshing check (issue 5); prints the figures.

    /usr/bin/python3 benchmarks/bench_export.py [--steps K]

1. ``export_pair`` of Table 1 pair No. 2 in all formats (STEP ×3, STL ×2, BREP ×2, FCStd,
   sliding.csv/png, report.json), with the time of each stage.
2. ``mesh_check`` of the same pair with K = 24 steps (25 positions) on the solids just
   built, with the cost per position (boolean common + the contact places).
"""
import argparse
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.append(os.environ.get("PATH_TO_FREECAD_LIBDIR", "/usr/lib/freecad-python3/lib"))

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402

from freecad.linegear.core.presets import preset  # noqa: E402
from freecad.linegear.model import export as ex  # noqa: E402
from freecad.linegear.model import meshcheck as mc  # noqa: E402
from freecad.linegear.model import wheel_placement  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=24)
    args = ap.parse_args()
    p = preset("table1_no2")
    out = tempfile.mkdtemp(prefix="linegear-bench-")
    t0 = time.perf_counter()
    try:
        rep = ex.export_pair(p, out)
        problems = []
    except ex.ExportError as e:              # files are written; the report lists problems
        import json
        with open(os.path.join(out, "report.json"), encoding="utf-8") as fh:
            rep = json.load(fh)
        problems = rep["problems"]
    total = time.perf_counter() - t0
    print(f"export of {p.name}, all formats, into {out}: {total:.2f} s")
    for stage, sec in rep["timings_s"].items():
        print(f"  {stage:<8} {sec:7.2f} s")
    size = sum(f["bytes"] for f in rep["files"])
    print(f"  {len(rep['files'])} files + report.json, {size / 1e6:.2f} MB")
    for w in ("driving", "driven"):
        s = rep["stl"]["wheels"][w]
        print(f"  {w} STL: {s['facets']} facets at {rep['stl']['linear_deflection_mm']} mm, "
              f"watertight {s['watertight']}")
    for msg in problems:
        print(f"  PROBLEM: {msg}")

    wheels = {}
    for j, name in ((1, "driving"), (2, "driven")):
        s = Part.read(os.path.join(out, f"{name}.brep"))
        s.Placement = wheel_placement(p, j, 0.0).inverse().multiply(s.Placement)
        wheels[j] = s
    t0 = time.perf_counter()
    res = mc.mesh_check(p, steps=args.steps, wheels=wheels)
    total = time.perf_counter() - t0
    rows = res["rows"]
    common = sum(r["seconds_common"] for r in rows) / len(rows)
    places = sum(len(r["places"]) for r in rows) / len(rows)
    print(f"mesh-check of {p.name}, K = {args.steps} ({len(rows)} positions): {total:.1f} s "
          f"(+ drive test), {res['seconds_per_position']:.2f} s per position: boolean common "
          f"{common:.2f} s, {places:.1f} contact places at "
          f"{(res['seconds_per_position'] - common) / places:.2f} s each")
    w = res["worst"]
    print(f"  worst interference {w['interference_volume']:.3g} mm³, penetration "
          f"{1e3 * w['penetration']:.3g} µm, contact offset {1e3 * w['contact_offset']:.3g} µm,"
          f" ratio from contacts {res['mean_ratio_contact']:.6f} (step by step max rel. "
          f"error {100 * w['ratio_contact_rel_error']:.4f} %, fitted per contact "
          f"{100 * res['ratio_contact_fit_rel_error']:.4f} %), positive drive "
          f"{res['drive_test']['positive_drive']}")


if __name__ == "__main__":
    main()
