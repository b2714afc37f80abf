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
    # what the flanks are, read-only: the paper's sweeps on the driving wheel, generated ones
    # on the driven (the default driven_flanks)
    assert (a.Flanks, b.Flanks) == ("swept", "generated")
    assert a.getEditorMode("Flanks") == ["ReadOnly"]
    assert kids["DrivenContact1"].Shape.ShapeType == "Edge"
    assert "BSpline" in type(kids["DrivenContact1"].Shape.Curve).__name__


def test_properties_follow_the_core_schema(pair):
    from freecad.linegear.core import params as P
    from freecad.linegear import model
    from freecad.linegear.model import features
    kinds = {"angle": "App::PropertyAngle", "length": "App::PropertyLength",
             "distance": "App::PropertyDistance", "float": "App::PropertyFloat",
             "int": "App::PropertyInteger", "bool": "App::PropertyBool",
             "choice": "App::PropertyEnumeration"}
    for spec in P.inputs():
        want = "App::PropertyFloat" if spec.unit == "rad" else kinds[spec.kind]
        assert pair.getTypeIdOfProperty(spec.prop) == want, spec.prop
        assert pair.getGroupOfProperty(spec.prop) == spec.group, spec.prop
        # the tooltip starts with the editor's label and the design-file unit
        tip = pair.getDocumentationOfProperty(spec.prop)
        assert tip.startswith(spec.title + (f" [{spec.unit}]" if spec.unit else "") + ": ")
        assert ("Auto" + spec.prop in pair.PropertiesList) == spec.auto, spec.prop
    for name, alt in P.ALTERNATIVES.items():
        assert pair.getTypeIdOfProperty(alt.prop) == "App::PropertyEnumeration"
        assert getattr(pair, alt.prop) in [m.prop for m in P.alternative_members(name)]
    assert pair.getGroupOfProperty("MeshingAngle") == "Meshing"
    assert pair.getTypeIdOfProperty("Placement") == "App::PropertyPlacement"
    assert pair.hasExtension("Part::AttachExtension")
    for old in ("Teeth", "N1Pitch", "N2Pitch"):                      # renamed in schema 2
        assert old not in pair.PropertiesList
    p = model.pair_parameters(pair)
    dq = P.derived_quantities(p)
    for d in P.DERIVED:
        if not d.prop:
            continue
        v = getattr(pair, d.prop)
        v = v.Value if hasattr(v, "Value") else v
        assert pair.getTypeIdOfProperty(d.prop) == kinds[d.kind]
        assert abs(v - dq[d.key][0]) < 1e-9, d.prop
        assert pair.getGroupOfProperty(d.prop) == "Derived"
        assert "ReadOnly" in pair.getEditorMode(d.prop)
    # Auto inputs show their derived default and are read-only while Auto is on
    assert pair.AutoProfileRadius and abs(pair.ProfileRadius.Value - p.r) < 1e-9
    assert "ReadOnly" in pair.getEditorMode("ProfileRadius")
    assert abs(pair.DrivenBore.Value - p.bore(2)) < 1e-9
    # t in rad, exactly (App::PropertyAngle would clamp it to ±360°: t spans turns)
    assert pair.RangeBy == "Height" and pair.TEnd == p.t1e
    assert features.input_value(pair, P.input_spec("t_end")) == p.t1e
    assert pair.getDocumentationOfProperty("TEnd").startswith("t1e meshing end [rad]: ")
    # a does not exist at θ0 = 90°: its property is hidden, not 0
    assert p.center_distance is None and "Hidden" in pair.getEditorMode("CenterDistance")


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
        # the placed first contact curves touch at the meshing point (docs/math.md §4)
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
    """An invalid value: the core's message in ``Problem`` (one console line, no exception),
    the derived outputs, the wheels and the last valid design as they were."""
    from freecad.linegear import model
    from freecad.linegear.core import DesignError
    v0 = _volumes(pair)
    built = [w.BuiltFrom for w in model.wheels(pair)]
    valid = model.last_valid_design(pair)
    n2 = pair.DrivenTeeth
    assert model.pair_problem(pair) == "" and valid == model.pair_parameters(pair).to_design()
    pair.Ratio = 7.5                      # N2 = 7.5·2 = 15 is an integer: valid
    pair.DrivingTeeth = 1                 # N2 = 7.5: not an integer
    doc.recompute()                       # must not raise
    try:
        msg = model.pair_problem(pair)
        assert msg == pair.Problem and "ratio" in msg and "not an integer" in msg, msg
        assert "Invalid" not in pair.State and pair.isValid()      # not an exception
        assert _volumes(pair) == pytest.approx(v0, rel=1e-12)
        assert [w.BuiltFrom for w in model.wheels(pair)] == built
        assert pair.DrivenTeeth == n2 and model.last_valid_design(pair) == valid
        with pytest.raises(DesignError):
            model.pair_parameters(pair)
    finally:
        pair.Ratio = 8.0
        pair.DrivingTeeth = 2
        doc.recompute()
    assert model.pair_problem(pair) == ""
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
    doc.openTransaction("dedendum")
    pair.AutoDedendum = False
    pair.Dedendum = 0.5
    doc.recompute()
    doc.commitTransaction()
    v1 = _volumes(pair)
    assert abs(v1[1] - v0[1]) > 1e-2
    doc.undo()
    doc.recompute()
    assert pair.AutoDedendum and _volumes(pair) == pytest.approx(v0, rel=1e-9)
    doc.redo()
    doc.recompute()
    assert not pair.AutoDedendum and pair.Dedendum.Value == pytest.approx(0.5)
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
    assert pair.AutoDedendum and pair.Dedendum.Value == pytest.approx(p.depth)
    assert pair.AutoAddendum and pair.Addendum.Value == pytest.approx(p.addendum)


def test_proxy_state_is_json(pair):
    from freecad.linegear import model
    for o in [pair] + list(model.children(pair).values()):
        state = o.Proxy.dumps()
        assert json.loads(json.dumps(state)) == state
        assert o.Proxy.__getstate__() == state
        clone = type(o.Proxy).__new__(type(o.Proxy))
        clone.loads(state)
        assert clone.Type == o.Proxy.Type


def _max_diff(pl_a, pl_b):
    return max(abs(x - y) for x, y in zip(pl_a.toMatrix().A, pl_b.toMatrix().A))


def test_pair_placement_moves_wheels_and_curves(pair, doc, fc):
    """Wheel placement = pair Placement × meshing placement, for the wheels and every curve;
    moving the pair rebuilds nothing, and the placed contact curves still touch."""
    from freecad.linegear import model
    from freecad.linegear.model import shapes
    p = model.pair_parameters(pair)
    before = dict(shapes.BUILD_COUNT)
    volumes = _volumes(pair)
    pl = fc.Placement(fc.Vector(10.0, -20.0, 30.0), fc.Rotation(fc.Vector(1, 2, 3), 40.0))
    pair.Placement = pl
    pair.MeshingAngle = 25.0
    doc.recompute()
    try:
        assert dict(shapes.BUILD_COUNT) == before                  # moved, not rebuilt
        assert _volumes(pair) == pytest.approx(volumes, rel=1e-12)
        phi = math.radians(25.0)
        for role, child in model.children(pair).items():
            want = pl.multiply(shapes.wheel_placement(p, child.Wheel, phi))
            assert _max_diff(child.Placement, want) < 1e-12, role
            assert "ReadOnly" in child.getEditorMode("Placement")
        kids = model.children(pair)
        e1, e2 = kids["DrivingContact1"].Shape, kids["DrivenContact1"].Shape
        assert e1.distToShape(e2)[0] < 1e-5
        # the driving axis is the pair's Z axis
        axis = kids["DrivingGear"].Placement.Rotation.multVec(fc.Vector(0, 0, 1))
        assert (axis - pl.Rotation.multVec(fc.Vector(0, 0, 1))).Length < 1e-12
    finally:
        pair.Placement = fc.Placement()
        pair.MeshingAngle = 0.0
        doc.recompute()
    a, _b = model.wheels(pair)
    assert _max_diff(a.Placement, fc.Placement()) < 1e-12


def test_attached_pair_follows_its_support(new_doc, fc):
    """The pair is attachable (FreeCAD's attachment): attached to a box corner it moves there
    with both wheels, and follows when the box moves."""
    from freecad.linegear import model
    doc = new_doc("Attach")
    pair = model.make_pair(doc, DESIGN, curves=False)
    box = doc.addObject("Part::Box", "Box")
    box.Placement.Base = fc.Vector(40.0, 0.0, 0.0)
    doc.recompute()
    support = "AttachmentSupport" if "AttachmentSupport" in pair.PropertiesList else "Support"
    setattr(pair, support, [(box, "Vertex8")])
    pair.MapMode = "Translate"
    doc.recompute()
    corner = box.Shape.Vertexes[7].Point
    p = model.pair_parameters(pair)
    from freecad.linegear.model import shapes
    a, b = model.wheels(pair)
    assert (pair.Placement.Base - corner).Length < 1e-9 and corner.x == pytest.approx(50.0)
    assert (a.Placement.Base - corner).Length < 1e-9
    want = pair.Placement.multiply(shapes.wheel_placement(p, 2, 0.0))
    assert _max_diff(b.Placement, want) < 1e-12
    box.Placement.Base = fc.Vector(0.0, 5.0, 0.0)
    doc.recompute()
    corner = box.Shape.Vertexes[7].Point
    assert corner.y == pytest.approx(15.0) and (a.Placement.Base - corner).Length < 1e-9
    assert all("Invalid" not in o.State for o in (pair, a, b))


def test_center_distance_shown_only_where_it_exists(new_doc):
    """a = m1 + m2/cos θ0: hidden at θ0 = 90° (undefined), shown read-only at 60°."""
    from freecad.linegear import model
    from freecad.linegear.core import presets
    doc = new_doc("CenterDistance")
    pair = model.make_pair(doc, presets.preset_path("intersecting_60deg"), curves=False)
    p = model.pair_parameters(pair)
    assert pair.PositionBy == "M2" and "ReadOnly" in pair.getEditorMode("CenterDistance")
    assert "Hidden" not in pair.getEditorMode("CenterDistance")
    assert pair.CenterDistance.Value == pytest.approx(p.center_distance, rel=1e-12)
    pair.ShaftAngle = 90.0
    pair.ConeAngle = 7.0
    doc.recompute()
    assert "Invalid" not in pair.State
    assert "Hidden" in pair.getEditorMode("CenterDistance")
    pair.ShaftAngle = 60.0
    doc.recompute()
    assert "Hidden" not in pair.getEditorMode("CenterDistance")
    pair.PositionBy = "CenterDistance"                    # now the input: editable
    assert pair.getEditorMode("CenterDistance") == [] and "ReadOnly" in pair.getEditorMode("M2")


# -- the document saved by the first release (tests/fixtures/make_pair_v1.py) ----------------
FIXTURE = os.path.join(os.path.dirname(__file__), "fixtures", "pair_v1_0.20.FCStd")

_INSPECT = r"""
import json, sys
sys.path.insert(0, {mod!r})
sys.path.append({lib!r})
import FreeCAD
doc = FreeCAD.openDocument({path!r})
from freecad.linegear import model
from freecad.linegear.core import params as P
from freecad.linegear.model import features
pair = doc.getObject("LineGearPair")
out = {{"version": pair.Proxy.version, "props": sorted(pair.PropertiesList)}}
out["types"] = {{n: pair.getTypeIdOfProperty(n) for n in pair.PropertiesList}}
out["inputs"] = {{s.key: features.input_value(pair, s) for s in P.inputs()}}
out["auto"] = {{s.key: getattr(pair, "Auto" + s.prop) for s in P.inputs() if s.auto}}
out["enums"] = [pair.RangeBy, pair.PositionBy]
out["meshing"] = pair.MeshingAngle.Value
out["placement"] = list(pair.Placement.toMatrix().A)
out["derived"] = {{d.prop: float(getattr(getattr(pair, d.prop), "Value", getattr(pair, d.prop)))
                  for d in P.DERIVED if d.prop}}
out["design"] = model.design_from_properties(pair)
p = model.pair_parameters(pair)
a, b = model.wheels(pair)
out["touched_on_open"] = ["Touched" in o.State for o in (pair, a, b)]
out["wheel_placements"] = [list(w.Placement.toMatrix().A) for w in (a, b)]
out["restored"] = [a.Shape.Volume, b.Shape.Volume]
out["shape_valid"] = [a.Shape.isValid(), b.Shape.isValid()]
doc.recompute()
out["built_from_current"] = [a.BuiltFrom == features.wheel_signature(p, 1),
                             b.BuiltFrom == features.wheel_signature(p, 2)]
out["after_recompute"] = [a.Shape.Volume, b.Shape.Volume]
out["states"] = [list(o.State) for o in (pair, a, b)]
if {save!r}:
    doc.saveAs({save!r})
print("JSON" + json.dumps(out))
"""


def _inspect(path, user_home, save=""):
    env = dict(os.environ, FREECAD_USER_HOME=user_home)
    code = _INSPECT.format(mod=MOD_LINK, lib=FREECAD_LIB, path=path, save=save)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    line = [x for x in r.stdout.splitlines() if x.startswith("JSON")][-1]
    return json.loads(line[4:])


def test_v1_document_migrates_and_reopens(fc, user_home, tmp_path):
    """The fixture saved by the first release opens with every old value in the renamed and
    retyped properties (schema 1 → 2), the pair's Placement is the identity (so the wheels
    stay where they were), and after save → reopen in a fresh process nothing changes."""
    import shutil
    from freecad.linegear.core import from_design
    from freecad.linegear.core.design import read_design
    src = str(tmp_path / "v1.FCStd")
    shutil.copy(FIXTURE, src)
    saved = str(tmp_path / "v2.FCStd")
    first = _inspect(src, user_home, save=saved)
    second = _inspect(saved, user_home)
    design = read_design(DESIGN)                         # what make_pair_v1.py made
    design["pair"]["t_start"] = 0.1
    design["tooth"] = {"profile_radius": 0.6}
    design["body"] = {"driven_bore": 5.0}
    want = from_design(design)
    for out in (first, second):
        assert out["version"] == 2
        for old in ("Teeth", "N1Pitch", "N2Pitch"):
            assert old not in out["props"]
        assert out["types"]["TStart"] == out["types"]["TEnd"] == "App::PropertyFloat"
        assert out["types"]["Placement"] == "App::PropertyPlacement"
        ins = out["inputs"]
        assert ins["teeth"] == 2 and ins["n1"] == 4.0 and ins["m1"] == 1.5
        assert ins["t_start"] == 0.1 and ins["t_end"] == pytest.approx(want.t1e, rel=1e-15)
        assert ins["height"] == 16.0 and ins["profile_radius"] == 0.6
        assert ins["driven_bore"] == 5.0 and ins["cone_angle"] == pytest.approx(7.0)
        assert out["auto"] == {"profile_radius": False, "addendum": True, "dedendum": True,
                               "driving_bore": True, "driven_bore": False, "margin": True,
                               "thickness": True,
                               # shafts and stand (issue 16): added by the migration, derived
                               "driving_bore_shape": True, "driven_bore_shape": True,
                               "driving_hub_length": True, "driving_hub_radius": True,
                               "driven_hub_length": True, "driven_hub_radius": True,
                               "axis_height": True,
                               # [material] (issue 15): added by the migration, from the preset
                               "E": True, "nu": True, "density": True,
                               "allowable_contact": True, "allowable_bending": True,
                               "safety_contact": True, "safety_bending": True}
        assert out["enums"] == ["Height", "M2"]
        assert out["meshing"] == pytest.approx(20.0)
        assert out["placement"] == [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]
        assert out["derived"]["DrivenAdvance"] == pytest.approx(32.0)
        assert out["derived"]["DrivenTeeth"] == 16
        assert out["design"] == {"name": "Table 1 No. 2", "pair": {
            "shaft_angle": 90.0, "ratio": 8.0, "teeth": 2, "allow_low_contact_ratio": False,
            "m1": 1.5, "n1": 4.0, "cone_angle": pytest.approx(7.0),
            "t_start": 0.1, "height": 16.0, "m2": 12.0},
            "tooth": {"profile_radius": 0.6, "profile_angle": pytest.approx(30.0),
                      # added by the migration, at their defaults (issue 12)
                      "backlash": 0.0, "driven_flanks": "generated"},
            "body": {"driven_bore": 5.0,
                     # added by the migration, at their defaults (issue 16); the derived
                     # ones (bore shapes, hubs, axis height) are Auto, see above
                     "driving_set_screw": False, "driven_set_screw": False,
                     "set_screw_diameter": 2.5, "flat_depth": 0.5, "keyway_width": 2.0,
                     "keyway_depth": 1.0, "print_clearance": 0.0},
            "stand": {"driving_bearing": "625", "driven_bearing": "608",
                      "stand_clearance": 2.0, "stand_wall": 5.0, "base_thickness": 6.0,
                      "base_screw_diameter": 4.5, "coupling_length": 25.0,
                      "coupling_diameter": 20.0, "motor_size": 42.3,
                      "motor_pilot_diameter": 22.5, "motor_hole_count": 4,
                      "motor_hole_circle": 43.84, "motor_hole_angle": 45.0,
                      "motor_hole_diameter": 3.4, "encoder_size": 40.0,
                      "encoder_pilot_diameter": 20.5, "encoder_hole_count": 3,
                      "encoder_hole_circle": 30.0, "encoder_hole_angle": 90.0,
                      "encoder_hole_diameter": 3.4},
            "material": {"preset": "sla_resin"}}     # added by the migration (issue 15)
        assert out["shape_valid"] == [True, True] and all(out["built_from_current"])
        assert all("Invalid" not in s for s in out["states"])
    # the first release's teeth ended on the pitch cones (issue 12) and its wheels had no hubs
    # (issue 16): neither saved shape spans this pair's body any more (the hub lies behind the
    # back face), so both are rebuilt on open, the pair touched; the recompute keeps them
    from freecad.linegear.model import shapes
    assert first["touched_on_open"][0] is True
    assert first["after_recompute"] == pytest.approx(first["restored"], rel=1e-12)
    # (this pair's wheels: the generated driven wheel's volume varies by ~5e-9 between runs)
    assert first["restored"] == pytest.approx([shapes.build_wheel(want, j).Volume
                                               for j in (1, 2)], rel=1e-7)
    assert second["restored"] == pytest.approx(first["after_recompute"], rel=1e-12)
    assert second["after_recompute"] == pytest.approx(second["restored"], rel=1e-12)
    assert second["touched_on_open"] == [False, False, False]    # nothing left to migrate
    for pl_second, pl_first in zip(second["wheel_placements"], first["wheel_placements"]):
        assert pl_second == pytest.approx(pl_first, abs=1e-12)
    # the driven wheel sits where the first release put it: meshing placement at φ = 20°
    want_pl = shapes.wheel_placement(want, 2, math.radians(20.0))
    assert first["wheel_placements"][1] == pytest.approx(list(want_pl.toMatrix().A), abs=1e-9)


def test_rename_keeps_value_and_auto_switch(fc, new_doc, tmp_path, monkeypatch):
    """The rename depth → dedendum (issue 12): a document saved while the table named the input
    ``depth`` (property Depth, switch AutoDepth) reopens with the value and the Auto switch
    under the new name, and an old design file still reads."""
    import dataclasses
    from freecad.linegear import model
    from freecad.linegear.core import from_design, params as P
    from freecad.linegear.model import features
    spec = P.input_spec("dedendum")
    assert spec.old_props == ("Depth",) and spec.old_keys == ("depth",)
    before = tuple(dataclasses.replace(s, key="depth", prop="Depth", old_props=(), old_keys=())
                   if s.key == "dedendum" else s for s in P.INPUTS)
    with monkeypatch.context() as m:                  # the table as it was before the rename
        m.setattr(P, "INPUTS", before)
        doc = new_doc("Rename")
        pair = model.make_pair(doc, DESIGN, curves=False)
        assert "Depth" in pair.PropertiesList and "Dedendum" not in pair.PropertiesList
        pair.AutoDepth = False
        pair.Depth = 0.5
        doc.recompute()
        path = str(tmp_path / "old_name.FCStd")
        doc.saveAs(path)
        fc.closeDocument(doc.Name)
    again = fc.openDocument(path)
    try:
        pair = again.getObject("LineGearPair")
        assert pair.Proxy.version == features.SCHEMA_VERSION
        assert "Depth" not in pair.PropertiesList and "AutoDepth" not in pair.PropertiesList
        assert pair.Dedendum.Value == 0.5 and pair.AutoDedendum is False
        assert pair.getGroupOfProperty("Dedendum") == "Tooth"
        assert model.design_from_properties(pair)["tooth"]["dedendum"] == 0.5
        assert model.pair_parameters(pair).depth == 0.5
        old_file = read_design_with(tooth={"depth": 0.6})
        assert from_design(old_file).depth == 0.6
        with pytest.raises(Exception) as e:
            from_design(read_design_with(tooth={"depth": 0.6, "dedendum": 0.6}))
        assert "given twice" in str(e.value)
    finally:
        fc.closeDocument(again.Name)


def test_retyped_property_keeps_its_value(fc, new_doc, tmp_path, monkeypatch):
    """A property whose kind changes (here a dummy float that becomes a length) is re-created
    with the new type and the old value when an older document opens."""
    import dataclasses
    import dummy_inputs as D
    from freecad.linegear import model
    from freecad.linegear.core import params as P
    from freecad.linegear.core.design import read_design
    from freecad.linegear.model import features
    D.add_dummies(monkeypatch)
    doc = new_doc("Retype")
    pair = model.make_pair(doc, D.with_given(read_design(DESIGN)), curves=False)
    assert pair.getTypeIdOfProperty("DummyModulus") == "App::PropertyFloat"
    path = str(tmp_path / "retype.FCStd")
    doc.saveAs(path)
    fc.closeDocument(doc.Name)
    monkeypatch.setattr(P, "INPUTS", tuple(
        dataclasses.replace(s, kind="length", unit="mm") if s.key == "dummy_modulus" else s
        for s in P.INPUTS))
    again = fc.openDocument(path)
    try:
        pair = again.getObject("LineGearPair")
        assert pair.getTypeIdOfProperty("DummyModulus") == "App::PropertyLength"
        assert pair.DummyModulus.Value == 2100.0 and pair.getGroupOfProperty("DummyModulus") \
            == "Dummy"
        assert model.pair_parameters(pair).value("dummy_modulus") == 2100.0
    finally:
        fc.closeDocument(again.Name)


def read_design_with(**sections):
    from freecad.linegear.core.design import read_design
    d = read_design(DESIGN)
    d.update(sections)
    return d


def test_an_input_is_one_table_entry_for_the_document(fc, new_doc, monkeypatch, user_home,
                                                      tmp_path):
    """The dummy inputs (tests/dummy_inputs.py, one table entry each) become typed properties
    in their groups (a choice an enumeration, a derived default with its Auto switch), carry
    their values both ways, shape the solids' signature where they should, and are added
    with their defaults to an old document when it opens."""
    import shutil
    import dummy_inputs as D
    from freecad.linegear import model
    from freecad.linegear.core import params as P
    from freecad.linegear.core.design import read_design
    from freecad.linegear.model import features
    D.add_dummies(monkeypatch)
    doc = new_doc("Dummies")
    pair = model.make_pair(doc, D.with_given(read_design(DESIGN)), curves=False)
    assert "Invalid" not in pair.State
    assert pair.getTypeIdOfProperty("DummyPreset") == "App::PropertyEnumeration"
    assert pair.getEnumerationsOfProperty("DummyPreset") == ["PLA", "PETG", "steel"]
    assert pair.DummyPreset == "PETG" and pair.getGroupOfProperty("DummyPreset") == "Dummy"
    assert pair.getTypeIdOfProperty("DummyClearance") == "App::PropertyLength"
    assert pair.DummyClearance.Value == 0.05 and pair.DummyModulus == 2100.0
    assert pair.DummyScrew is True and pair.AutoDummyHub is False and pair.DummyHub.Value == 3.0
    assert pair.getDocumentationOfProperty("DummyModulus").startswith("E dummy modulus [MPa]: ")
    assert pair.DummyTwiceN1.Value == 8.0 and "ReadOnly" in pair.getEditorMode("DummyTwiceN1")
    design = model.design_from_properties(pair)
    assert design["dummy"] == {"dummy_preset": "PETG", "dummy_modulus": 2100.0}
    assert design["body"]["dummy_hub"] == 3.0 and design["body"]["dummy_screw"] is True
    # edits in the property editor reach the core; only shaping inputs change the signature
    p = model.pair_parameters(pair)
    sig = features.wheel_signature(p, 1)
    pair.DummyModulus = 2500.0
    q = model.pair_parameters(pair)
    assert q.value("dummy_modulus") == 2500.0 and features.wheel_signature(q, 1) == sig
    pair.DummyClearance = 0.1
    q = model.pair_parameters(pair)
    assert q.value("dummy_clearance") == 0.1 and features.wheel_signature(q, 1) != sig
    pair.AutoDummyHub = True
    doc.recompute()
    q = model.pair_parameters(pair)
    assert pair.DummyHub.Value == pytest.approx(2 * q.bore(1), rel=1e-12)
    assert "ReadOnly" in pair.getEditorMode("DummyHub")
    # documents saved before the entries existed (the first release's, and a current one)
    # get them with their defaults when they open
    src = str(tmp_path / "v1.FCStd")
    shutil.copy(FIXTURE, src)
    monkeypatch.setattr(P, "INPUTS", P.INPUTS[:-len(D.DUMMY_INPUTS)])         # without them
    monkeypatch.setattr(P, "DERIVED", P.DERIVED[:-len(D.DUMMY_DERIVED)])
    current = new_doc("WithoutDummies")
    model.make_pair(current, DESIGN, curves=False)
    current.saveAs(str(tmp_path / "v2.FCStd"))
    fc.closeDocument(current.Name)
    D.add_dummies(monkeypatch)
    for path in (src, str(tmp_path / "v2.FCStd")):
        old = fc.openDocument(path)
        try:
            pair = old.getObject("LineGearPair")
            assert pair.DummyPreset == "PLA" and pair.DummyClearance.Value == 0.0
            assert pair.DummyModulus == 3500.0 and pair.DummyScrew is False
            assert pair.AutoDummyHub
            assert model.pair_parameters(pair).value("dummy_preset") == "PLA"
        finally:
            fc.closeDocument(old.Name)


_SCHEMA_WITH_DUMMIES = r"""
import json, sys
sys.path.insert(0, {mod!r})
sys.path.insert(0, {tests!r})
sys.path.append({lib!r})
from freecad.linegear.core import params as P
import dummy_inputs as D
P.INPUTS = P.INPUTS + D.DUMMY_INPUTS             # the one-line addition, before any import
P.DERIVED = P.DERIVED + D.DUMMY_DERIVED
from freecad.linegear.core import load_design, from_design
from freecad.linegear.core.design import read_design
from freecad.linegear.model import export
s = export.REPORT_SCHEMA["properties"]
p = from_design(D.with_given(read_design({design!r})))
report = export.build_report(p, 0.0, None)
out = {{"inputs": s["design"]["properties"]["inputs"]["properties"]["dummy"],
       "derived": s["derived"]["required"],
       "problems": export.validate_report(report["design"], s["design"])
                   + export.validate_report(report["derived"], s["derived"]),
       "report_material": report["design"]["inputs"]["dummy"]}}
print("JSON" + json.dumps(out))
"""


def test_an_input_is_one_table_entry_for_the_report_schema(user_home):
    """report.json's schema is generated from the tables when export is imported: with the
    dummies added first, it types and requires them, and a report of a design giving them
    passes it."""
    env = dict(os.environ, FREECAD_USER_HOME=user_home)
    code = _SCHEMA_WITH_DUMMIES.format(mod=MOD_LINK, tests=os.path.dirname(__file__),
                                       lib=FREECAD_LIB, design=DESIGN)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads([x for x in r.stdout.splitlines() if x.startswith("JSON")][-1][4:])
    assert out["inputs"]["required"] == ["dummy_preset", "dummy_modulus"]
    assert out["inputs"]["properties"]["dummy_preset"]["enum"] == ["PLA", "PETG", "steel"]
    assert "dummy_twice_n1" in out["derived"] and out["problems"] == []
    assert out["report_material"] == {"dummy_preset": "PETG", "dummy_modulus": 2100.0}
