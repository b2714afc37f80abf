"""Mesh check: the measurement machinery on stand-in solids with known answers, then the
real Table 1 wheels (read back from the batch export) through a meshing cycle, and the CLI."""
import json
import math
import os
import sys

import numpy as np
import pytest

from conftest import FREECAD_LIB, example

if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)
import FreeCAD  # noqa: E402
import Part  # noqa: E402

from freecad.linegear.cli import main  # noqa: E402
from freecad.linegear.core import load_design  # noqa: E402
from freecad.linegear.core import assembly as asm  # noqa: E402
from freecad.linegear.core import geometry as geo  # noqa: E402
from freecad.linegear.model import meshcheck as mc  # noqa: E402


# -- analytic contact places -------------------------------------------------------------------
@pytest.mark.parametrize("stem", ["table1_no1", "table1_no2", "parallel_0deg"])
def test_contact_places_lie_on_both_placed_curves(stem):
    """Every place found at φ is where the placed driving curve (tooth k) meets the placed
    driven curve, and over a cycle the mean number of places per flank is the contact ratio."""
    p = load_design(example(f"{stem}.toml"))
    counts = []
    for phi in np.linspace(0.0, 2 * math.pi / p.N1, 400, endpoint=False):
        places = mc.contact_places(p, phi)
        counts.append(sum(1 for c in places if c[0] == 1))
        for curve, k, t, pt in places:
            d = asm.driving_placement(p, phi)
            q = d.apply(geo.tooth_rotation(p.driving, k) @ geo.contact_curve(p.driving, t, curve))
            assert np.linalg.norm(q - pt) <= 1e-9
            assert p.t1s - 1e-12 <= t <= p.t1e + 1e-12
    assert np.mean(counts) == pytest.approx(p.contact_ratio, abs=0.01)


def test_curve_parameter_inverts_the_contact_curve():
    p = load_design(example("intersecting_60deg.toml"))
    for j in (1, 2):
        w = p.wheel(j)
        for t in np.linspace(w.t_start, w.t_end, 7):
            for k in range(w.N):
                q = geo.tooth_rotation(w, k) @ geo.contact_curve(w, t, 2)
                assert mc.curve_parameter(p, j, q) == pytest.approx(t, abs=1e-12)


# -- the gap / touch-angle machinery on stand-in solids (known answers) -----------------------
R_ARM = 10.0


def stand_in_checker(offset):
    """A fixed 'driving' block x ∈ [−1, 0] and a 'driven' block at radius R_ARM from its axis,
    x ∈ [offset, offset + 1]: offset < 0 overlaps by −offset, > 0 leaves that clearance.
    Turning the driven block by δ about its axis tilts it: its face x = offset reaches x = 0
    first at the corner nearest to (δ < 0, parting) or farthest from (δ > 0, closing) the
    axis, at radius R_ARM ∓ 0.5: touch angle atan(offset / (R_ARM ∓ 0.5))."""
    p = load_design(example("table1_no2.toml"))
    a = Part.makeBox(1, 1, 2, FreeCAD.Vector(-1, -0.5, -1))
    b = Part.makeBox(1, 1, 2, FreeCAD.Vector(offset, R_ARM - 0.5, -1))
    chk = mc.MeshChecker(p, wheels={1: a, 2: b})
    chk.radius = 2.0

    def placement(params, j, phi):
        if j == 1:
            return FreeCAD.Placement()
        return FreeCAD.Placement(FreeCAD.Vector(0, -R_ARM, 0), FreeCAD.Rotation())
    chk._placement = placement
    return chk


@pytest.mark.parametrize("pen", [0.004, 0.03])
def test_penetration_and_touch_angle_of_overlapping_blocks(pen):
    chk = stand_in_checker(-pen)
    m = chk.measure_place(0.0, 1, 0, 0.0, np.zeros(3))
    assert m["status"] == "interference" and m["side"] == -1
    assert m["touch_angle"] == pytest.approx(-math.atan(pen / (R_ARM - 0.5)), rel=1e-3)
    assert m["slope"] == pytest.approx(R_ARM - 0.5, rel=1e-3)      # mm of gap per radian
    assert m["penetration"] == pytest.approx(pen, rel=1e-3)
    assert chk.common_volume(0.0).Volume == pytest.approx(2 * pen, rel=1e-9)


def test_clearance_of_separated_blocks():
    gap = 0.01
    m = stand_in_checker(gap).measure_place(0.0, 2, 0, 0.0, np.zeros(3))
    assert m["status"] == "clearance" and m["gap"] == pytest.approx(gap, rel=1e-9)
    assert m["clearance"] == pytest.approx(gap, rel=1e-9) and m["penetration"] == 0.0
    assert m["touch_angle"] == pytest.approx(math.atan(gap / (R_ARM + 0.5)), rel=1e-3)
    assert m["side"] == -1 and m["slope"] == pytest.approx(R_ARM + 0.5, rel=1e-3)


# -- the real Table 1 wheels, through the CLI ----------------------------------------------
@pytest.fixture(scope="module")
def table1_checks(tmp_path_factory):
    """``linegear mesh-check`` on Table 1 pairs No. 1 and No. 2 (K = 3), with --json/--png."""
    d = tmp_path_factory.mktemp("meshcheck")
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["mesh-check", example("table1_no1.toml"), example("table1_no2.toml"),
                   "--steps", "3", "--json", str(d / "mc.json"), "--png", str(d / "mc.png")])
    data = json.loads((d / "mc.json").read_text())
    return {"rc": rc, "stdout": buf.getvalue(), "png": d / "mc.png",
            "table1_no1": data["designs"][0], "table1_no2": data["designs"][1]}


def test_mesh_check_cli_outputs(table1_checks, capsys):
    assert table1_checks["rc"] == 0
    out = table1_checks["stdout"]
    assert "mesh-check Table 1 No. 1: K = 3 steps over 2π/N1 = 180° (4 positions)" in out
    assert out.count("worst values:") == 2 and "interference against the sliding rate:" in out
    assert table1_checks["png"].stat().st_size > 20000
    with pytest.raises(SystemExit) as e:
        main(["mesh-check", example("table1_no2.toml"), "--steps", "1"])
    assert e.value.code == 2 and "--steps = 1: too small (allowed: ≥ 2)" in capsys.readouterr().err


def test_table1_interference_is_small_and_ordered_by_sliding(table1_checks):
    """Measured on the solids: the boolean common stays below 1e-6 mm³ for both pairs, and
    pair No. 1 (|σ| up to 0.127) shows at least as much as No. 2 (|σ| < 0.005).  With the
    current tooth model both are exactly zero (see the README: the tooth tops lie on top
    cones that touch along the meshing line), so the ordering holds with equality."""
    no1, no2 = table1_checks["table1_no1"], table1_checks["table1_no2"]
    assert no1["sigma_absmax"] > 0.1 > 0.005 > no2["sigma_absmax"]
    for res in (no1, no2):
        assert res["worst"]["interference_volume"] <= 1e-6
        assert res["worst"]["unassigned_volume"] <= 1e-6
        assert res["worst"]["penetration"] <= 1e-3
    assert no1["worst"]["interference_volume"] >= no2["worst"]["interference_volume"]
    assert no1["worst"]["penetration"] >= no2["worst"]["penetration"]


@pytest.mark.parametrize("stem", ["table1_no1", "table1_no2"])
def test_table1_contacts_and_ratio(table1_checks, stem):
    res = table1_checks[stem]
    p = load_design(example(f"{stem}.toml"))
    rows = res["rows"]
    assert len(rows) == 4
    for r in rows:
        assert r["both_in_contact"]                         # no backlash at the nominal place
        for m in r["places"]:
            assert m["gap"] <= mc.TOUCH_TOL
            assert m["edge_gap"] <= 1e-4
            # mm from the analytic point; along the curves the crossing is ill-conditioned
            # where they are nearly tangent (σ ≈ 0), so this is looser than the edge gap
            assert m["contact_offset"] <= 1e-2
            assert m["t1"] == pytest.approx(m["t"], abs=3e-3)
    # the ratio implied by the contact points, and the cycle closes on itself
    assert res["mean_ratio_contact"] == pytest.approx(p.i, rel=1e-3)
    assert res["worst"]["ratio_contact_rel_error"] <= 5e-3          # step by step (K = 3)
    assert res["ratio_contact_fits"] and res["ratio_contact_fit_rel_error"] <= 1e-3
    assert len(rows[0]["places"]) == len(rows[-1]["places"])
    assert res["periodicity"]["interference_volume"] <= 1e-9
    # consistency of the drive verdict with what the flank pairs did
    if not res["drive_test"]["positive_drive"]:
        assert all(m["status"] != "interference" for r in rows for m in r["places"])
