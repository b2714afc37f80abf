"""Model layer, document behaviour: LineGearPair and its children in a FreeCAD document.

Covers issue 3's "Objects" and "Behaviour": typed properties from the core schema, derived
read-only outputs, children, MeshingAngle only moves, any input change rebuilds, invalid
values (error state, old shapes kept), undo/redo, save -> reopen in a fresh process.
One pair (Table 1 No. 2) is shared by the module; tests restore what they change.
"""
import json
import math
import os
import subprocess
import sys

import pytest

from conftest import EXAMPLES, FREECAD_LIB, MOD_LINK

DESIGN = os.path.join(EXAMPLES, "table1_no2.toml")


@pytest.fixture(scope="module")
def doc(fc):
    d = fc.newDocument("LineGearModel")
    d.UndoMode = 1
    yield d
    fc.closeDocument(d.Name)


@pytest.fixture(scope="module")
def pair(doc):
    from freecad.linegear import model
    return model.make_pair(doc, DESIGN)


def _volumes(pair):
    from freecad.linegear import model
    a, b = model.wheels(pair)
    return a.Shape.Volume, b.Shape.Volume


def test_objects_types_and_children(pair, doc):
    from freecad.linegear import model
    assert pair.TypeId == "App::FeaturePython"
    assert pair.Proxy.Type == "LineGearPair" and model.is_pair(pair)
    kids = model.children(pair)
    assert set(kids) == {"DrivingGear", "DrivenGear", "DrivingContact1", "DrivingContact2",
                         "DrivingAux1", "DrivingAux2", "DrivenContact1", "DrivenContact2",
                         "DrivenAux1", "DrivenAux2"}
    for role, o in kids.items():
        assert o.TypeId == "Part::FeaturePython"
        assert o.Pair == pair
        want = "LineGearWheel" if role.endswith("Gear") else "LineGearCurve"
        assert o.Proxy.Type == want
        assert "Invalid" not in o.State
    a, b = model.wheels(pair)
    assert a.Shape.ShapeType == "Solid" and a.Shape.isValid()
    assert b.Shape.ShapeType == "Solid" and b.Shape.isValid()
    assert kids["DrivenContact1"].Shape.ShapeType == "Edge"
    assert "BSpline" in type(kids["DrivenContact1"].Shape.Curve).__name__


def test_properties_follow_the_core_schema(pair):
    from freecad.linegear.core.params import INPUTS, derived_quantities
    from freecad.linegear import model
    kinds = {"angle": "App::PropertyAngle", "length": "App::PropertyLength",
             "float": "App::PropertyFloat", "int": "App::PropertyInteger",
             "bool": "App::PropertyBool"}
    for spec in INPUTS:
        want = "App::PropertyDistance" if spec.prop == "CenterDistance" else kinds[spec.kind]
        assert pair.getTypeIdOfProperty(spec.prop) == want, spec.prop
        assert pair.getGroupOfProperty(spec.prop) == spec.group, spec.prop
    assert pair.getGroupOfProperty("MeshingAngle") == "Meshing"
    p = model.pair_parameters(pair)
    dq = derived_quantities(p)
    for key, prop in (("theta2", "Theta2"), ("N2", "DrivenTeeth"), ("n2", "N2Pitch"),
                      ("contact_ratio", "ContactRatio"), ("s2", "S2"), ("phi1FR", "Phi1FR")):
        v = getattr(pair, prop)
        v = v.Value if hasattr(v, "Value") else v
        assert abs(v - dq[key][0]) < 1e-9, prop
        assert pair.getGroupOfProperty(prop) == "Derived"
        assert "ReadOnly" in pair.getEditorMode(prop)
    # Auto inputs show their derived default and are read-only while Auto is on
    assert pair.AutoProfileRadius and abs(pair.ProfileRadius.Value - p.r) < 1e-9
    assert "ReadOnly" in pair.getEditorMode("ProfileRadius")
    assert abs(pair.DrivenBore.Value - p.bore(2)) < 1e-9
    assert pair.RangeBy == "Height" and abs(pair.TEnd - p.t1e) < 1e-12


def test_pair_parameters_round_trip(pair):
    from freecad.linegear import model
    from freecad.linegear.core import load_design
    p = model.pair_parameters(pair)
    q = load_design(DESIGN)
    for f in ("theta0", "i", "m1", "n1", "m2", "N1", "t1s", "t1e", "theta1"):
        assert abs(float(getattr(p, f)) - float(getattr(q, f))) < 1e-9, f
    assert p.r == pytest.approx(q.r, abs=1e-12) and p.depth == pytest.approx(q.depth, abs=1e-12)


def test_meshing_angle_only_moves(pair, doc, fc):
    import Part
    from freecad.linegear import model
    from freecad.linegear.core.assembly import meshing_point
    from freecad.linegear.model import shapes
    a, b = model.wheels(pair)
    before = dict(shapes.BUILD_COUNT)
    v = _volumes(pair)
    p = model.pair_parameters(pair)
    phi = 0.5 * (p.t1s + p.t1e)
    pair.MeshingAngle = math.degrees(phi)
    doc.recompute()
    try:
        assert dict(shapes.BUILD_COUNT) == before          # no solid rebuilt
        assert _volumes(pair) == pytest.approx(v, rel=1e-12)
        rot = a.Placement.Rotation.multVec(fc.Vector(1, 0, 0))
        assert abs(math.atan2(rot.y, rot.x) - phi) < 1e-9
        # the placed first contact curves touch at the meshing point (line-gear-math.md §4)
        kids = model.children(pair)
        e1, e2 = kids["DrivingContact1"].Shape, kids["DrivenContact1"].Shape
        assert e1.distToShape(e2)[0] < 1e-5
        m = Part.Vertex(fc.Vector(*meshing_point(p, phi)))
        assert e1.distToShape(m)[0] < 1e-5 and e2.distToShape(m)[0] < 1e-5
        # the driven wheel turned by −φ/i about u2
        pl = shapes.wheel_placement(p, 2, phi)
        assert max(abs(x - y) for x, y in zip(b.Placement.toMatrix().A,
                                              pl.toMatrix().A)) < 1e-12
    finally:
        pair.MeshingAngle = 0.0
        doc.recompute()


def test_input_change_rebuilds(pair, doc):
    from freecad.linegear import model
    from freecad.linegear.model import features, shapes
    features._SHAPE_CACHE.clear()
    v0 = _volumes(pair)
    before = dict(shapes.BUILD_COUNT)
    pair.ProfileAngle = 25.0
    doc.recompute()
    try:
        assert shapes.BUILD_COUNT[1] == before.get(1, 0) + 1
        assert shapes.BUILD_COUNT[2] == before.get(2, 0) + 1
        v1 = _volumes(pair)
        assert abs(v1[0] - v0[0]) > 1e-3 and abs(v1[1] - v0[1]) > 1e-3
        assert model.pair_parameters(pair).profile_angle == pytest.approx(math.radians(25))
    finally:
        pair.ProfileAngle = 30.0
        doc.recompute()
    assert _volumes(pair) == pytest.approx(v0, rel=1e-9)
    # going back to a recent parameter set comes from the in-process cache, same solid
    again = dict(shapes.BUILD_COUNT)
    pair.ProfileAngle = 25.0
    doc.recompute()
    assert dict(shapes.BUILD_COUNT) == again and _volumes(pair) == pytest.approx(v1, rel=1e-12)
    pair.ProfileAngle = 30.0
    doc.recompute()
    assert _volumes(pair) == pytest.approx(v0, rel=1e-9)


def test_invalid_value_error_state_keeps_shapes(pair, doc):
    from freecad.linegear import model
    from freecad.linegear.core import DesignError
    v0 = _volumes(pair)
    pair.Ratio = 7.5                      # N2 = 7.5·2 = 15 is an integer: valid
    pair.Teeth = 1                        # N2 = 7.5: not an integer
    doc.recompute()                       # must not raise
    try:
        assert "Invalid" in pair.State
        msg = pair.getStatusString()
        assert "ratio" in msg and "not an integer" in msg, msg
        assert _volumes(pair) == pytest.approx(v0, rel=1e-12)
        with pytest.raises(DesignError):
            model.pair_parameters(pair)
    finally:
        pair.Ratio = 8.0
        pair.Teeth = 2
        doc.recompute()
    assert "Invalid" not in pair.State
    assert _volumes(pair) == pytest.approx(v0, rel=1e-9)


def test_set_parameters_validates_first(pair):
    from freecad.linegear import model
    from freecad.linegear.core import DesignError
    bad = {"pair": {"shaft_angle": 90.0, "ratio": 8.0, "teeth": 2, "m1": -1.0, "n1": 4.0,
                    "m2": 12.0, "height": 16.0}}
    with pytest.raises(DesignError) as e:
        model.set_parameters(pair, bad)
    assert "m1" in str(e.value)
    assert pair.M1.Value == pytest.approx(1.5)


def test_undo_redo_restores_shape(pair, doc):
    from freecad.linegear import model
    v0 = _volumes(pair)
    doc.openTransaction("depth")
    pair.AutoDepth = False
    pair.Depth = 0.5
    doc.recompute()
    doc.commitTransaction()
    v1 = _volumes(pair)
    assert abs(v1[1] - v0[1]) > 1e-2
    doc.undo()
    doc.recompute()
    assert pair.AutoDepth and _volumes(pair) == pytest.approx(v0, rel=1e-9)
    doc.redo()
    doc.recompute()
    assert not pair.AutoDepth and pair.Depth.Value == pytest.approx(0.5)
    assert _volumes(pair) == pytest.approx(v1, rel=1e-9)
    doc.undo()
    doc.recompute()
    assert _volumes(pair) == pytest.approx(v0, rel=1e-9)
    assert model.pair_parameters(pair).depth_input is None


_REOPEN = r"""
import json, sys
sys.path.insert(0, {mod!r})
sys.path.append({lib!r})
import FreeCAD
doc = FreeCAD.openDocument({path!r})
from freecad.linegear import model
out = {{"objects": {{}}}}
for o in doc.Objects:
    proxy = getattr(o, "Proxy", None)
    out["objects"][o.Name] = getattr(proxy, "Type", None)
pair = doc.getObject("LineGearPair")
p = model.pair_parameters(pair)
out["params"] = [p.theta0, p.i, p.m1, p.n1, p.m2, p.N1, p.t1s, p.t1e, p.theta1, p.r, p.depth]
a, b = model.wheels(pair)
out["restored"] = [a.Shape.Volume, b.Shape.Volume]
a.BuiltFrom = ""
b.BuiltFrom = ""          # force a full rebuild
pair.touch()
doc.recompute()
out["rebuilt"] = [a.Shape.Volume, b.Shape.Volume]
out["valid"] = [a.Shape.isValid(), b.Shape.isValid()]
out["states"] = [list(o.State) for o in (pair, a, b)]
print("JSON" + json.dumps(out))
"""


def test_save_and_reopen_in_fresh_process(pair, doc, user_home, tmp_path):
    from freecad.linegear import model
    path = str(tmp_path / "pair.FCStd")
    doc.saveAs(path)
    p = model.pair_parameters(pair)
    v = _volumes(pair)
    env = dict(os.environ, FREECAD_USER_HOME=user_home)
    code = _REOPEN.format(mod=MOD_LINK, lib=FREECAD_LIB, path=path)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    line = [x for x in r.stdout.splitlines() if x.startswith("JSON")][-1]
    out = json.loads(line[4:])
    types = out["objects"]
    assert types["LineGearPair"] == "LineGearPair"
    assert types["DrivingGear"] == "LineGearWheel" and types["DrivenGear"] == "LineGearWheel"
    assert sum(1 for t in types.values() if t == "LineGearCurve") == 8
    want = [p.theta0, p.i, p.m1, p.n1, p.m2, p.N1, p.t1s, p.t1e, p.theta1, p.r, p.depth]
    assert out["params"] == pytest.approx(want, rel=1e-12)
    assert out["restored"] == pytest.approx(list(v), rel=1e-9)
    assert out["rebuilt"] == pytest.approx(list(v), rel=1e-9)
    assert out["valid"] == [True, True]
    assert all("Invalid" not in s for s in out["states"])


def test_pair_section_only_design_builds_with_derived_sizes(new_doc):
    """A design with only its [pair] section builds; tooth and body sizes are derived.  This
    one (θ0 = 120°) gives the driven position as a centre distance, which is negative."""
    from freecad.linegear import model
    a = 4.0 + 22.93 / math.cos(math.radians(120.0))          # a = m1 + m2/cos θ0 (Eq. 10)
    design = {"pair": {"shaft_angle": 120.0, "ratio": 4.0, "teeth": 2, "m1": 4.0, "n1": 3.0,
                       "cone_angle": 30.0, "center_distance": a, "height": 12.0}}
    doc = new_doc()
    pair = model.make_pair(doc, design)
    p = model.pair_parameters(pair)
    assert p.profile_radius is None and p.depth_input is None
    assert pair.PositionBy == "CenterDistance" and pair.CenterDistance.Value == pytest.approx(a)
    assert p.m2 == pytest.approx(22.93) and pair.M2.Value == pytest.approx(22.93)
    for w in model.wheels(pair):
        assert w.Shape.isValid() and w.Shape.Volume > 0 and "Invalid" not in w.State
    assert pair.AutoDepth and pair.Depth.Value == pytest.approx(p.depth)


def test_proxy_state_is_json(pair):
    from freecad.linegear import model
    for o in [pair] + list(model.children(pair).values()):
        state = o.Proxy.dumps()
        assert json.loads(json.dumps(state)) == state
        assert o.Proxy.__getstate__() == state
        clone = type(o.Proxy).__new__(type(o.Proxy))
        clone.loads(state)
        assert clone.Type == o.Proxy.Type
