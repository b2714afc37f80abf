"""The test stand (issue 16): rebuild times and the checks on the solids (printed figures,
nothing asserted; tests/test_stand.py asserts the checks).

    /usr/bin/python3 benchmarks/bench_stand.py [--repeat N] [--angles K] [DESIGN ...]

For each design (default: Table 1 No. 2 and the θ0 = 60°/120° examples): the layout
(core.stand.layout), the solid (model.stand.build_stand), a Stand input changed on a
LineGearStand in a document (its recompute: the stand alone, the wheels stay), and the
measurements of model.stand.measure — the least distance from the stand to each wheel over a
full turn in K positions (default 12), the bearing seats' deviation from the pair's axes,
validity; and how long the layout takes to refuse a stand that cannot fit (the parallel
example).  Each time is the best of ``--repeat`` runs (default 3): the machines are shared.
"""
import argparse
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.append(os.environ.get("PATH_TO_FREECAD_LIBDIR", "/usr/lib/freecad-python3/lib"))

import FreeCAD  # noqa: E402

from bench_rebuild import best  # noqa: E402
from freecad.linegear import model  # noqa: E402
from freecad.linegear.core import DesignError, load_design  # noqa: E402
from freecad.linegear.core import stand as ST  # noqa: E402
from freecad.linegear.model import shapes  # noqa: E402
from freecad.linegear.model import stand as MS  # noqa: E402

DESIGNS = ["table1_no2.toml", "intersecting_60deg.toml", "intersecting_120deg.toml"]


def document_rebuild(path, repeat):
    """Best time of a stand recompute after a Stand input changed (BaseThickness)."""
    doc = FreeCAD.newDocument("bench_stand")
    try:
        pair = model.make_pair(doc, path, curves=False)
        stand = model.make_stand(doc, pair)
        values = iter([7.0, 6.0] * repeat)

        def change():
            pair.BaseThickness = next(values)
            t = time.perf_counter()
            doc.recompute()
            return time.perf_counter() - t
        times = [change() for _ in range(repeat)]
        assert stand.Problem == ""
        return min(times)
    finally:
        FreeCAD.closeDocument(doc.Name)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("designs", nargs="*", metavar="DESIGN")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--angles", type=int, default=12)
    a = ap.parse_args(argv)
    paths = a.designs or [os.path.join(ROOT, "examples", d) for d in DESIGNS]
    print(f"LineGear test stand benchmark (best of {a.repeat}; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores)")
    for path in paths:
        p = load_design(path)
        t_layout, lay = best(lambda: ST.layout(p), a.repeat)
        t_solid, solid = best(lambda: MS.build_stand(p, lay), a.repeat)
        t_doc = document_rebuild(path, a.repeat)
        wheels = shapes.build_pair_shapes(p)
        t = time.perf_counter()
        m = MS.measure(p, solid, wheels, angles=a.angles, stand=lay)
        t_measure = time.perf_counter() - t
        print(f"{os.path.basename(path)}: θ0 = {math.degrees(p.theta0):g}°, axis height "
              f"{lay.height:g} mm, chains moved back {lay.offsets[1]:g} / {lay.offsets[2]:g} mm")
        print(f"  layout {t_layout:6.3f} s   solid {t_solid:6.3f} s   document recompute "
              f"(BaseThickness) {t_doc:6.3f} s   measure ({a.angles} angles) {t_measure:6.1f} s")
        print(f"  solid: valid {m['valid']}, {m['solids']} solid(s), "
              f"{m['volume_mm3']:.0f} mm³")
        for name in ("driving", "driven"):
            w, ax = m["wheels"][name], m["axes"][name]
            print(f"  {name:7s}: least distance to the stand over a turn "
                  f"{w['least_distance_mm']:8.4f} mm (stand clearance "
                  f"{p.value('stand_clearance'):g}); {ax['seats']} seats, axis deviation "
                  f"{ax['max_deviation_mm']:.2e} mm over 1 m")
    # a stand that cannot be laid out: the chains run side by side (parallel axes, 24 mm
    # apart) and are pushed back to PUSH_MAX before the refusal names the motor size
    p = load_design(os.path.join(ROOT, "examples", "parallel_0deg.toml"))

    def refuse():
        try:
            ST.layout(p)
        except DesignError as e:
            return e.parameter
        return None
    t_refuse, which = best(refuse, a.repeat)
    print(f"parallel_0deg.toml: layout refused ({which}) in {t_refuse:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
