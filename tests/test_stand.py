"""The test stand (issue 16) on the solids, for Table 1 No. 2 and the θ0 = 60°/120° examples:
one valid solid, clear of both wheels over a full turn (B-rep distances at 12 angles of each
wheel), bearing seats on the pair's axes within 1e-6 mm; the LineGearStand object rebuilds
with the pair, follows its Placement, saves and reopens; `linegear export --stand`."""
import json
import os
import subprocess

import numpy as np
import pytest

from conftest import example, linegear_command
from freecad.linegear.core import load_design

DESIGNS = ["table1_no2.toml", "intersecting_60deg.toml", "intersecting_120deg.toml"]


@pytest.fixture(scope="module", params=DESIGNS)
def measured(request, fc):
    from freecad.linegear.model import shapes
    from freecad.linegear.model import stand as MS
    p = load_design(example(request.param))
    wheels = shapes.build_pair_shapes(p)
    solid = MS.build_stand(p)
    return request.param, p, wheels, solid, MS.measure(p, solid, wheels, angles=12)


def test_one_valid_solid(measured):
    _name, _p, _w, solid, m = measured
    assert m["valid"] and m["solids"] == 1 and len(solid.Shells) == 1
    assert solid.Shells[0].isClosed() and solid.Volume > 1e4


def test_clear_of_both_wheels_over_a_full_turn(measured):
    name, p, _w, _s, m = measured
    gap = p.value("stand_clearance")
    for wheel in ("driving", "driven"):
        w = m["wheels"][wheel]
        assert w["angles"] == 12
        assert w["least_distance_mm"] >= gap - 1e-6, (name, wheel, w)


def test_seats_on_the_pairs_axes(measured):
    """Both bearing seats of each shaft lie on the pair's axis: the seat cylinders' axes
    deviate from it by at most 1e-6 mm over a metre (so an angle of 1e-9 would show)."""
    name, _p, _w, _s, m = measured
    for wheel in ("driving", "driven"):
        a = m["axes"][wheel]
        assert a["seats"] == 2 and a["max_deviation_mm"] <= 1e-6, (name, wheel, a)


def test_seat_axes_against_the_wheels_own_axes(measured):
    """The same with the axes read off the wheel solids (their hub cylinders)."""
    import Part
    from freecad.linegear.core import stand as ST
    from freecad.linegear.model import stand as MS
    _name, p, wheels, solid, _m = measured
    for j, wheel in zip((1, 2), wheels):
        hub = [f.Surface for f in wheel.Faces if isinstance(f.Surface, Part.Cylinder)
               and abs(f.Surface.Radius - p.shaft(j).hub_radius) < 1e-9]
        assert hub
        c, a = hub[0].Center, hub[0].Axis           # placed with the wheel
        _key, (_d, D, _B) = ST.bearing(p, j)
        seats = MS.seat_axes(solid, 0.5 * D + p.value("print_clearance"))
        assert len(seats) == 2
        for centre, axis in seats:
            assert MS.line_deviation(centre, axis, np.array([c.x, c.y, c.z]),
                                     np.array([a.x, a.y, a.z])) <= 1e-6


def test_least_distance_is_the_brep_distance(fc):
    """The pruned face-pair distance of model.stand agrees with OCC's distance of the whole
    shapes (here: the stand and the driving wheel of Table 1 No. 2)."""
    from freecad.linegear.model import shapes
    from freecad.linegear.model import stand as MS
    p = load_design(example("table1_no2.toml"))
    driving = shapes.build_pair_shapes(p)[0]
    solid = MS.build_stand(p)
    assert MS.least_distance(solid, driving) == pytest.approx(solid.distToShape(driving)[0],
                                                              abs=1e-9)


def test_stand_object_follows_the_pair(new_doc, tmp_path):
    import FreeCAD
    from freecad.linegear import model
    doc = new_doc("StandDoc")
    pair = model.make_pair(doc, example("table1_no2.toml"))
    stand = model.make_stand(doc, pair)
    assert stand.Proxy.Type == "LineGearStand" and model.stands(pair) == [stand]
    assert stand.Shape.isValid() and len(stand.Shape.Solids) == 1
    assert stand.DrivingShaftLength.Value > 0 and stand.AxisHeightUsed.Value == 31.0
    built, wheel_sig = stand.BuiltFrom, model.wheels(pair)[1].BuiltFrom
    ymin = stand.Shape.BoundBox.YMin
    pair.StandClearance = 4.0                      # a Stand input: the stand rebuilds
    doc.recompute()
    assert stand.BuiltFrom != built and model.wheels(pair)[1].BuiltFrom == wheel_sig
    assert stand.Shape.BoundBox.YMin < ymin        # a higher axis (default H = … + clearance)
    pl = FreeCAD.Placement(FreeCAD.Vector(5, -7, 11), FreeCAD.Rotation(FreeCAD.Vector(1, 1, 0), 25))
    pair.Placement = pl
    doc.recompute()
    q = FreeCAD.Vector(3, 4, 5)
    assert stand.Placement.multVec(q).distanceToPoint(pl.multVec(q)) < 1e-9
    path = str(tmp_path / "stand.FCStd")
    doc.saveAs(path)
    name = doc.Name
    FreeCAD.closeDocument(name)
    doc = FreeCAD.openDocument(path)
    try:
        again = [o for o in doc.Objects if getattr(getattr(o, "Proxy", None), "Type", None)
                 == "LineGearStand"]
        assert len(again) == 1 and again[0].Shape.isValid()
        assert again[0].Placement.multVec(q).distanceToPoint(pl.multVec(q)) < 1e-9
        doc.recompute()
        assert "Invalid" not in again[0].State
    finally:
        FreeCAD.closeDocument(doc.Name)


def test_a_design_the_stand_cannot_take_is_its_problem_not_an_exception(new_doc):
    """A Stand input the pair accepts but the stand cannot be built from (a 608 bearing on the
    5 mm driving shaft): the stand's recompute prints one line and sets its Problem, keeps its
    last valid solid and stays usable; a good value rebuilds it and clears the Problem."""
    from freecad.linegear import model
    doc = new_doc("StandProblem")
    pair = model.make_pair(doc, example("table1_no2.toml"), curves=False)
    stand = model.make_stand(doc, pair)
    volume, built = stand.Shape.Volume, stand.BuiltFrom
    assert stand.Problem == ""
    pair.DrivingBearing = "608"
    doc.recompute()
    assert pair.Problem == "" and "driving_bearing = '608'" in stand.Problem
    assert "allowed: 625" in stand.Problem
    assert stand.BuiltFrom == built and stand.Shape.Volume == pytest.approx(volume, rel=1e-12)
    assert "Invalid" not in stand.State
    pair.DrivingBearing = "625"
    pair.BaseThickness = 8.0
    doc.recompute()
    assert stand.Problem == "" and stand.BuiltFrom != built
    assert stand.Shape.Volume > volume                 # 2 mm more base
    pair.ShaftAngle = 200.0                            # the pair itself invalid: its Problem
    doc.recompute()
    assert pair.Problem and stand.Problem == "" and stand.Shape.isValid()


def test_a_stand_that_cannot_fit_leaves_no_object(new_doc):
    from freecad.linegear import model
    from freecad.linegear.core import DesignError
    doc = new_doc("StandBad")
    pair = model.make_pair(doc, example("parallel_0deg.toml"))
    with pytest.raises(DesignError) as e:
        model.make_stand(doc, pair)
    assert e.value.parameter == "stand.motor_size"
    assert model.stands(pair) == [] and not [o for o in doc.Objects if "Stand" in o.Name]


def linegear(*args, timeout=900):
    """The `linegear` command as installed (tools/linegear.py through the Mod link)."""
    return subprocess.run(linegear_command(*args), capture_output=True, text=True,
                          timeout=timeout)


def test_export_with_the_stand(tmp_path):
    r = linegear("export", example("table1_no2.toml"), "--out", str(tmp_path / "o"),
                 "--formats", "step,stl,3mf", "--stand")
    assert r.returncode == 0, r.stderr
    folder = tmp_path / "o" / "table1_no2"
    report = json.loads((folder / "report.json").read_text())
    names = {f["name"] for f in report["files"]}
    assert {"stand.step", "stand.stl", "stand.3mf", "assembly.step", "assembly.3mf"} <= names
    assert report["problems"] == []
    st = report["stand"]
    assert st["valid"] and st["solids"] == 1 and st["stl"]["watertight"]
    assert min(w["least_distance_mm"] for w in st["wheels"].values()) >= 2.0 - 1e-6
    assert max(a["max_deviation_mm"] for a in st["axes"].values()) <= 1e-6
    assert report["checks"]["step_readback"]["assembly"]["solids"] == 3
    assert report["checks"]["step_readback"]["stand"]["volume_rel_error"] < 1e-6
    printed = report["3mf"]["stand"]["objects"]["Stand"]
    assert printed["watertight"] and printed["on_plate"]
    assert printed["bottom_area_rel_error"] < 1e-3          # the base's bottom on the plate
    assert set(report["3mf"]["assembly"]["objects"]) == {"DrivingGear", "DrivenGear", "Stand"}


def test_export_refuses_a_stand_that_cannot_fit(tmp_path):
    r = linegear("export", example("parallel_0deg.toml"), "--out", str(tmp_path / "o"),
                 "--formats", "brep", "--stand", timeout=300)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "stand.motor_size = 42.3" in lines[0] and "allowed:" in lines[0]


def test_least_distance_bounds_never_exceed_the_distance(fc):
    """The lower bounds by which stand.least_distance orders and skips face pairs — a planar
    face's plane against a box, a cylindrical face's radius against the box's range of
    distances from its axis — never exceed OCC's distance from the face to a solid box (200
    random boxes around a bounded plane and a cylinder), are positive where a box stands
    clear; a B-spline face's pieces hold it; and the least distance between a stand-like plate with a bore and a wheel-like
    disc equals the smallest over all face pairs."""
    import FreeCAD
    import Part
    from freecad.linegear.model import stand as MS
    V = FreeCAD.Vector
    plane = Part.makePlane(20, 10, V(-10, -5, 0), V(0.3, 0.2, 1))
    cyl = Part.makeCylinder(4.0, 12.0, V(1, 2, -6), V(0.2, -0.1, 1)).Faces[0]
    assert isinstance(cyl.Surface, Part.Cylinder)
    rng = np.random.default_rng(7)
    faces = [plane, cyl]
    clear = 0
    for _ in range(100):
        lo = rng.uniform(-15, 12, 3)
        size = rng.uniform(0.5, 6, 3)
        box = Part.makeBox(*size, V(*lo))
        boxes = MS._boxes([box])
        planes, cylinders = MS._surfaces(faces)
        bounds = [MS._plane_gaps(planes, boxes)[0, 0], MS._cylinder_gaps(cylinders, boxes)[0, 0]]
        for face, bound in zip(faces, bounds):
            d = face.distToShape(box)[0]
            assert bound <= d + 1e-9, (bound, d, lo, size)
            clear += bound > 0
    assert clear > 50
    # a B-spline face's pieces (boxes of blocks of its poles) hold every point of it
    surf = Part.BSplineSurface()
    surf.interpolate([[V(x, 3 * np.sin(0.5 * x + 0.3 * y), y + 0.2 * x * x) for y in range(9)]
                      for x in range(12)])
    face = Part.Face(surf)
    owner, pieces = MS._pieces([face])
    assert len(pieces) > 4 and (owner == 0).all()
    u0, u1, v0, v1 = face.ParameterRange
    for u in np.linspace(u0, u1, 23):
        for v in np.linspace(v0, v1, 17):
            q = face.valueAt(u, v)
            q = np.array([q.x, q.y, q.z])
            assert ((pieces[:, 0] <= q + 1e-9) & (q <= pieces[:, 1] + 1e-9)).all(axis=1).any()
    plate = Part.makeBox(40, 40, 5, V(-20, -20, 8)).cut(Part.makeCylinder(3, 5, V(0, 0, 8)))
    disc = Part.makeCylinder(15, 4, V(2, 1, 0)).cut(Part.makeCylinder(2, 4, V(2, 1, 0)))
    exhaustive = min(f.distToShape(g)[0] for f in plate.Faces for g in disc.Faces)
    assert MS.least_distance(plate, disc) == pytest.approx(exhaustive, abs=1e-9)
    assert MS.least_distance(plate, disc) == pytest.approx(4.0, abs=1e-9)
