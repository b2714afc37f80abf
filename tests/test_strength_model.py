"""Strength with FreeCAD: flank curvatures against the built wheels' B-rep faces, the FEM chain
(Gmsh + CalculiX) on a cantilever of known answer and on a tooth at two mesh sizes, and the
``linegear strength`` / ``linegear export --torque`` commands.

The FEM tests are marked ``slow`` (deselect with ``-m "not slow"``) and skip where CalculiX or
Gmsh is missing (Debian 13 has no calculix-ccx package)."""
import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import MOD_LINK, example

from freecad.linegear.core import contact as C
from freecad.linegear.core import materials as M
from freecad.linegear.core import presets
from freecad.linegear.core import strength as S

MISSING = [f"{prog} (Debian package {pkg})" for prog, pkg in (("ccx", "calculix-ccx"),
                                                             ("gmsh", "gmsh"))
           if shutil.which(prog) is None]
HAVE_FEM = not MISSING
needs_fem = pytest.mark.skipif(not HAVE_FEM, reason="FEM: not installed: " + ", ".join(MISSING)
                               + "; Debian 13 has no calculix-ccx package, Debian 12 has 2.20")


def _brep_curvatures(fc, face, point, normal):
    """Principal curvatures (convex-positive w.r.t. the outward ``normal``) of a B-rep face at
    the point nearest ``point``."""
    import Part
    v = fc.Vector(*point)
    u, w = face.Surface.parameter(v)
    k = sorted(face.Surface.curvature(u, w, t) for t in ("Min", "Max"))
    n = face.Surface.normal(u, w)
    # OCC's curvature is along the surface normal (of the surface, not the face): convex with
    # an outward normal means negative along it
    sign = -1.0 if np.dot([n.x, n.y, n.z], normal) > 0 else 1.0
    d = face.distToShape(Part.Vertex(v))[0]
    return sorted(sign * x for x in k), d


@pytest.mark.parametrize("key,flanks,where", [("table1_no2", "generated", (0.65, 0.5)),
                                              ("parallel_0deg", "generated", (0.65, 0.5)),
                                              ("table1_no2", "swept", (0.65, 0.5))])
def test_flank_curvatures_against_the_brep_faces(fc, key, flanks, where):
    """Both flanks' principal curvatures at the contact point against Face.Surface.curvature of
    the built wheels (own frames): within 1 % for the analytic arc sweeps; within 2.5 % for the
    generated driven flank, whose B-rep face is a cubic B-spline interpolating a 30 × 13 grid of
    the swept boundary (shapes.GENERATED_GRID): its curvature across the tooth (13 heights over
    the whole tooth) is the interpolant's: 0.73 % off (parallel_0deg) and 0.58 % (table1_no2)
    in the larger principal curvature when this grid was first tried, 2.19 % and 1.41 % with
    the earlier 24 × 11 grid; the smaller one within 0.08 %. The surface itself is checked against finite differences
    of conjugate.swept_flank within 1 % in test_strength_core."""
    from freecad.linegear.model import fem, shapes
    p = presets.preset(key).replace(driven_flanks=flanks)
    phi = np.array([(1 - f) * p.t1s + f * p.t1e for f in where])
    st = C.contact_state(p, phi)
    cv = C.summary_curvatures(st)
    for j, lo, hi, sgn in ((1, "driving_min", "driving_max", 1.0),
                           (2, "driven_min", "driven_max", -1.0)):
        wheel = shapes.build_wheel(p, j)
        for k in range(len(phi)):
            P, (n,) = fem.to_wheel_frame(p, j, phi[k], st.point[k], (st.normal[k],))
            out = sgn * n
            fi = fem.loaded_face(wheel, P, out)
            got, dist = _brep_curvatures(fc, wheel.Faces[fi], P, out)
            want = sorted([cv[lo][k], cv[hi][k]])
            assert dist < 1e-3
            scale = max(abs(want[0]), abs(want[1]))
            tol = 0.025 if (j == 2 and flanks == "generated") else 0.01    # see the docstring
            for g, w in zip(got, want):
                assert abs(g - w) <= tol * max(abs(w), 0.05 * scale), (j, k, got, want)


def test_no3_contact_points_on_the_built_wheels(fc):
    """Table 1 No. 3 (σ ≠ 0): every reference contact point lies on the built driving wheel
    (within 0.01 µm) and on the built driven wheel, except where the conjugate contact is cut
    away on the driven flank — where the real driven flank (conjugate.swept_flank, the boundary
    of the space the driving tooth sweeps) lies behind the contact point by more than 1 µm
    (t ≈ 0.4–0.9): there the driven wheel is more than 3 µm away (measured 5.4–54 µm).

    On the driven wheel "on" means within 1 µm (measured at most 0.41 µm) except within two
    cells of the generated flank's grid (shapes.GENERATED_GRID) past the crease where the swept
    boundary changes from the cut to the conjugate sheet: the cubic interpolation through the
    grid rounds the crease off and shapes._conservative pushes it into the tooth, so there
    within 3 µm (measured 2.53 µm at t = 1.01 and 1.70 µm at t = 1.11 with the 30 × 13 grid;
    1.67 µm at t = 1.01 with the earlier 24 × 11)."""
    import Part
    from freecad.linegear.core import conjugate as CJ
    from freecad.linegear.model import fem, shapes
    p = presets.preset("table1_no3")
    phi = np.linspace(p.t1s, p.t1e, 41)
    st = C.contact_state(p, phi)
    have = np.all(np.isfinite(st.point), axis=1)
    wheels = {j: shapes.build_wheel(p, j) for j in (1, 2)}
    dist = np.zeros((len(phi), 2))
    for k in np.nonzero(have)[0]:
        for j in (1, 2):
            P, _ = fem.to_wheel_frame(p, j, phi[k], st.point[k])
            dist[k, j - 1] = wheels[j].distToShape(Part.Vertex(fc.Vector(*P)))[0]
    q = CJ.to_driven(p, st.point[have], phi[have])
    u2, h2 = CJ.halfplane_coords(p.driven, q)
    turn = CJ.driven_flank_turn(p, 1)
    back = float(np.arctan2(turn[1, 0], turn[0, 0]))
    U, _ = CJ.swept_flank(p, 1, np.arctan2(q[:, 1], q[:, 0]) - back, h2)
    t, d, behind = phi[have], dist[have], np.diag(U) - u2
    cut = behind > 1e-3
    table = np.c_[t, d, behind]
    assert cut.any() and t[cut].max() < 1.0, table
    assert d[:, 0].max() < 1e-5, table
    assert d[cut, 1].min() > 3e-3, table
    # one grid cell along the tooth in t1: the computed azimuth range over its cells, × i
    lo, hi = CJ.flank_azimuths(p, 1, extra=0.0)
    cell = (hi - lo) / (shapes.GENERATED_GRID[0] - 1) * p.i
    near = ~cut & (t < t[cut].max() + 2 * cell)
    assert near.any() and d[near, 1].max() < 3e-3, table
    assert d[~cut & ~near, 1].max() < 1e-3, table


@needs_fem
@pytest.mark.slow
def test_fem_cantilever_against_beam_theory(fc, tmp_path):
    """A 40 × 4 × 4 mm steel cantilever fixed at one end, 100 N of pressure on a 1 mm strip
    of its top face at the other end, through the same chain as the teeth (fem.solve_solid:
    Gmsh, the CalculiX deck, the .frd): the tip deflection against Euler–Bernoulli plus
    Timoshenko shear and the bending stress on the top and bottom faces at mid-span against
    M·c/I, within 3 % (measured: −0.8 % and 0.05 % with 1 mm elements); the reaction at the
    fixed end balances the load."""
    import Part
    from freecad.linegear.model import fem, femio
    V = fc.Vector
    L, b, h, P = 40.0, 4.0, 4.0, 100.0
    mat = M.preset("steel")
    tip = Part.Face(Part.makePolygon([V(L - 1, 0, h), V(L, 0, h), V(L, b, h), V(L - 1, b, h),
                                      V(L - 1, 0, h)]))
    solid = Part.makeBox(L, b, h).generalFuse([tip])[1][0][0]

    def faces(pred):
        return [k for k, f in enumerate(solid.Faces) if pred(f.CenterOfMass, f.Area)]
    groups = {fem.FIXED: faces(lambda c, a: abs(c.x) < 1e-9),
              fem.PATCH: faces(lambda c, a: abs(c.z - h) < 1e-9 and abs(a - b) < 1e-9),
              3: faces(lambda c, a: abs(c.z - h) < 1e-9 and a > 2 * b),
              4: faces(lambda c, a: abs(c.z) < 1e-9)}
    assert all(len(v) == 1 for v in groups.values()), groups
    sol = fem.solve_solid(solid, groups, femio.SizeField(1.0, 1.0), P, (0, 0, -1), mat,
                          str(tmp_path), "beam")
    m = sol.mesh
    assert sol.load_forces.sum(axis=0) == pytest.approx([0, 0, -P], abs=1e-9 * P)
    assert sol.reaction == pytest.approx([0, 0, P], abs=1e-5 * P)
    I = b * h ** 3 / 12
    G = mat.E / (2 * (1 + mat.nu))
    a = L - 0.5                                    # the load's centre
    # deflection at the tip of a load at a: P a² (3L − a) / 6EI, plus shear P a / (κ G A)
    w_tip = P * a * a * (3 * L - a) / (6 * mat.E * I) + P * a / (5 / 6 * G * b * h)
    tip_nodes = np.abs(m.xyz[:, 0] - L) < 1e-9
    assert -sol.u[tip_nodes, 2].mean() == pytest.approx(w_tip, rel=0.03)
    x = L / 2
    sigma = P * (a - x) * (h / 2) / I
    for tag in (3, 4):                             # top (tension) and bottom (compression)
        pts, vm = femio.level_line(m, m.tris[tag], m.xyz[:, 0], x, sol.vm)
        middle = np.abs(pts[:, 1] - b / 2) < b / 4
        assert middle.sum() >= 2
        assert vm[middle] == pytest.approx(np.full(middle.sum(), sigma), rel=0.03)


@pytest.fixture(scope="module")
def no2_fem(fc, tmp_path_factory):
    """Table 1 No. 2 in POM at T1 = 0.05 N·m: the FEM of both wheels at two element sizes
    near the contact (0.2 and 0.16 tooth heights, the default), the finer one with its
    analysis objects in a document."""
    from freecad.linegear.model import fem, shapes
    p = presets.preset("table1_no2")
    mat = M.preset("pom")
    res = S.analyse(p, 0.05, mat)
    wheels = {j: shapes.build_wheel(p, j) for j in (1, 2)}
    H = fem.tooth_height(p)
    base = tmp_path_factory.mktemp("fem")
    coarse = fem.analyse_wheels(p, res, mat, fine=0.2 * H, wheels=wheels, document=False,
                                working_dir=str(base / "coarse"))
    fine = fem.analyse_wheels(p, res, mat, wheels=wheels, working_dir=str(base / "fine"))
    yield {"p": p, "res": res, "mat": mat, "coarse": coarse, "fine": fine}
    fc.closeDocument(fine["doc"].Name)


@needs_fem
@pytest.mark.slow
def test_tooth_root_stress_at_two_mesh_sizes(no2_fem):
    """Both wheels' root stress (on the root surface half a tooth height from the sharp root
    edge) from element sizes of 0.2 and 0.16 tooth heights within 5 % of each other (measured:
    0.4 % driving, 0.7 % driven); the peak
    at the sharp edge itself is higher (singular); the finer mesh has more nodes (measured
    1.47 times driving: its sector reaches down to the bore in the hub, coarse; 1.58 driven)."""
    for name in ("driving", "driven"):
        a = no2_fem["coarse"]["wheels"][name]
        b = no2_fem["fine"]["wheels"][name]
        assert b["nodes"] > 1.3 * a["nodes"]
        assert abs(a["root_stress_MPa"] - b["root_stress_MPa"]) \
            <= 0.05 * max(a["root_stress_MPa"], b["root_stress_MPa"]), (name, a, b)
        assert b["root_peak_node_MPa"] > 1.2 * b["root_stress_MPa"]
        assert b["root_stress_at_height_mm"] == pytest.approx(-no2_fem["p"].depth, abs=1e-3)


@needs_fem
@pytest.mark.slow
def test_tooth_load_reaches_the_mesh(no2_fem):
    """The pressure on the contact patch sums to F_n (Σ p·dA), its resultant is F_n along the
    contact normal to within the normal's turn along the contact line (< 2 %), the reaction
    at the fixed bore balances it (CalculiX's total reaction, to its printed digits), and the
    tooth deflects along the load."""
    fem_out = no2_fem["fine"]
    F = fem_out["normal_force_N"]
    assert F == pytest.approx(max(no2_fem["res"]["table"]["normal_force_N"]), rel=1e-12)
    for name, w in fem_out["wheels"].items():
        R = np.array(w["load_resultant_N"])
        assert w["normal_force_applied_N"] == pytest.approx(F, rel=1e-12)
        assert 0.98 * F <= np.linalg.norm(R) <= F * (1 + 1e-9)
        assert np.array(w["reaction_N"]) == pytest.approx(-R, abs=1e-5 * F)
        assert w["equilibrium_error_N"] < 1e-4 * F
        assert w["patch_area_mesh_mm2"] == pytest.approx(w["patch_area_mm2"], rel=1e-3)
        assert 0 < w["tooth_deflection_mm"] < w["deflection_mm"]
        assert w["stiffness_N_mm"] == pytest.approx(F / w["deflection_mm"], rel=1e-12)


@needs_fem
@pytest.mark.slow
def test_tooth_fem_objects_stay_in_the_document(no2_fem):
    """The analysis of each wheel is in the document: sector, CalculiX solver, material, the
    fixed bore and the contact pressure on its faces, the mesh that was solved and the
    results read back (FreeCAD's von Mises equals ours)."""
    fem_out = no2_fem["fine"]
    doc = fem_out["doc"]
    for name, w in fem_out["wheels"].items():
        o = {k: doc.getObject(v) for k, v in w["objects"].items()}
        assert all(v is not None for v in o.values()), w["objects"]
        group = o["analysis"].Group
        for role in ("solver", "material", "fixed", "pressure", "mesh", "result"):
            assert o[role] in group, role
        assert o["mesh"].FemMesh.NodeCount == w["nodes"]
        assert o["pressure"].References[0][0] is o["part"]
        assert max(o["result"].vonMises) == pytest.approx(w["von_mises_max_MPa"], rel=1e-4)


def test_material_in_the_document_without_a_rebuild(new_doc, tmp_path):
    """The [material] inputs are document properties (from the input table): a design's
    values arrive, editing one changes the pair's material and rebuilds no wheel."""
    from freecad.linegear import model
    from freecad.linegear.model import shapes
    design = tmp_path / "pom.toml"
    design.write_text(open(example("table1_no2.toml")).read()
                      + '\n[material]\npreset = "pom"\nallowable_bending = 20.0\n')
    doc = new_doc("Material")
    pair = model.make_pair(doc, str(design))
    doc.recompute()
    assert pair.MaterialPreset == "pom" and pair.AllowableBendingStress == 20.0
    assert pair.PoissonRatio == M.PRESETS["pom"].nu and pair.AutoPoissonRatio
    before = dict(shapes.BUILD_COUNT)
    pair.AutoYoungsModulus = False
    pair.YoungsModulus = 2500.0
    pair.MaterialPreset = "pa12"
    doc.recompute()
    assert dict(shapes.BUILD_COUNT) == before                    # no solid rebuilt
    m = M.from_params(model.pair_parameters(pair))
    assert (m.name, m.E, m.nu, m.allowable_bending) == (M.PRESETS["pa12"].name, 2500.0,
                                                         M.PRESETS["pa12"].nu, 20.0)


def linegear(*args, env=None):
    code = ("import sys; sys.path.insert(0, %r); from freecad.linegear.cli import main; "
            "sys.exit(main(sys.argv[1:]))" % MOD_LINK)
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=900, env=env)


def test_strength_command_without_fem(tmp_path):
    design = tmp_path / "pair.toml"
    design.write_text(open(example("table1_no2.toml")).read()
                      + '\n[material]\npreset = "pom"\nallowable_contact = 60.0\n')
    r = linegear("strength", str(design), "--torque", "0.02", "--no-fem", "--json",
                 str(tmp_path / "s.json"), "--png", str(tmp_path / "s.png"), "--points", "9")
    assert r.returncode == 0, r.stderr
    assert "bending (FEM): skipped (--no-fem)" in r.stdout
    assert "torque for a safety factor of 1 in contact" in r.stdout
    data = json.load(open(tmp_path / "s.json"))
    assert data["material"]["allowable_contact"] == 60.0
    assert data["material"]["source"]["allowable_contact"] == "user value"
    assert len(data["table"]["t"]) == 9 and os.path.getsize(tmp_path / "s.png") > 10000


@needs_fem
@pytest.mark.slow
def test_strength_command_with_fem(tmp_path):
    """linegear strength with the FEM: the bending lines, the torque for a bending safety
    factor of 1 (T1·allowable/σ_root), the JSON and the saved analysis document."""
    r = linegear("strength", example("table1_no2.toml"), "--torque", "0.05", "--material",
                 "pom", "--points", "13", "--json", str(tmp_path / "s.json"), "--fcstd",
                 str(tmp_path / "fem.FCStd"))
    assert r.returncode == 0, r.stderr
    assert "torque for a safety factor of 1 in bending" in r.stdout
    data = json.load(open(tmp_path / "s.json"))
    fem_out, s = data["fem"], data["summary"]
    assert fem_out["status"] == "ok" and set(fem_out["wheels"]) == {"driving", "driven"}
    worst = max(w["root_stress_MPa"] for w in fem_out["wheels"].values())
    assert s["root_stress_max_MPa"] == worst
    assert s["torque_bending_safety1_Nm"] == pytest.approx(0.05 * 28.0 / worst, rel=1e-12)
    assert os.path.getsize(tmp_path / "fem.FCStd") > 10000


def test_check_and_export_take_a_material_section(tmp_path):
    """linegear check lists the [material] inputs; export --torque uses the design's
    material (the values it gives on top of its preset)."""
    design = tmp_path / "pair.toml"
    design.write_text(open(example("table1_no2.toml")).read()
                      + '\n[material]\npreset = "pa12"\nE = 1700.0\n')
    r = linegear("check", str(design))
    assert r.returncode == 0, r.stderr
    assert re.search(r"\n\s+preset\s+= pa12\n", r.stdout)
    assert re.search(r"\n\s+E\s+E\s+= 1700 MPa\n", r.stdout)
    r = linegear("export", str(design), "--out", str(tmp_path / "out"), "--formats", "brep",
                 "--torque", "0.02")
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.load(open(tmp_path / "out" / "pair" / "report.json"))
    mat = rep["strength"]["material"]
    assert mat["name"].startswith("PA12") and mat["E"] == 1700.0
    assert mat["source"]["E"] == "user value"
    assert rep["design"]["inputs"]["material"] == {"preset": "pa12", "E": 1700.0}


def test_strength_command_says_when_calculix_is_missing(tmp_path):
    env = dict(os.environ, PATH=str(tmp_path))          # no ccx, no gmsh on this PATH
    r = linegear("strength", example("table1_no2.toml"), "--torque", "0.02", "--points", "5",
                 env=env)
    assert r.returncode == 0, r.stderr
    assert "bending (FEM): skipped: CalculiX/Gmsh not installed: ccx (Debian package " \
           "calculix-ccx)" in r.stdout
    assert "largest p0" in r.stdout


def test_strength_command_when_the_fem_fails(tmp_path):
    """A FEM that fails (here: a stand-in analyse_wheels raising FemError, as Gmsh or a wheel
    that does not build would) loses nothing else: the table and summary are printed, the JSON
    written with the FEM's status and reason, one error line, exit code 1 (not bad input)."""
    code = ("import sys; sys.path.insert(0, %r)\n"
            "from freecad.linegear.cli.export_cmds import bootstrap_freecad\n"
            "bootstrap_freecad()\n"
            "from freecad.linegear.model import fem, femio\n"
            "def fail(*a, **k):\n"
            "    raise femio.FemError('wheel 2: Gmsh made no mesh')\n"
            "fem.available = lambda: (True, '')\n"
            "fem.analyse_wheels = fail\n"
            "from freecad.linegear.cli import main\n"
            "sys.exit(main(sys.argv[1:]))\n" % MOD_LINK)
    r = subprocess.run([sys.executable, "-c", code, "strength", example("table1_no2.toml"),
                        "--torque", "0.02", "--points", "5", "--json", str(tmp_path / "s.json")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, r.stderr
    assert "largest p0" in r.stdout and "bending (FEM): failed: wheel 2: Gmsh made no mesh" \
        in r.stdout
    assert r.stderr.splitlines()[-1] == ("linegear strength: error: bending (FEM) failed: "
                                         "wheel 2: Gmsh made no mesh")
    data = json.load(open(tmp_path / "s.json"))
    assert data["fem"] == {"status": "failed", "reason": "wheel 2: Gmsh made no mesh"}
    assert len(data["table"]["t"]) == 5


@pytest.mark.parametrize("args,words", [
    (["--torque", "0"], "--torque = 0: the driving torque T1 loads the flanks (allowed: a "
     "finite torque > 0 N·m)"),
    (["--torque", "abc"], "--torque = 'abc': "),
    (["--torque", "nan"], "--torque = nan: "),
    (["--torque", "2e7"], "--torque = 2e+07: beyond any gear (allowed: (0, 1e7] N·m)"),
    (["--torque", "1", "--friction", "-1"], "--friction = -1: μ is a coefficient of sliding "
     "friction (allowed: a friction coefficient in [0, 1])"),
    (["--torque", "1", "--friction", "1.5"], "--friction = 1.5: a friction coefficient above 1"),
    (["--torque", "1", "--speed", "0"], "--speed = 0: "),
    (["--torque", "1", "--points", "1"], "--points = 1: the table along t needs two rows "
     "(allowed: an integer ≥ 2)"),
    (["--torque", "1", "--material", "wood"], "--material = 'wood': unknown material preset "
     "(allowed: one of sla_resin, pom, pa12, steel)")])
def test_strength_command_bad_values(args, words):
    """A bad load value: exit code 2 and one line naming the option, its value, the allowed
    range and the reason (the core's checks, not argparse's usage text)."""
    r = linegear("strength", example("table1_no2.toml"), "--no-fem", *args)
    assert r.returncode == 2 and "strength" not in r.stdout   # (FreeCAD 1.0 prints its path)
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("linegear strength: error: ")
    assert words in r.stderr


def test_export_bad_load_value_before_any_work(tmp_path):
    r = linegear("export", example("table1_no2.toml"), "--out", str(tmp_path / "out"),
                 "--torque", "1", "--friction", "2")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "linegear export: error: --friction = 2: " in r.stderr
    assert not (tmp_path / "out" / "table1_no2").exists()


def test_export_report_has_the_strength_results(tmp_path):
    r = linegear("export", example("table1_no2.toml"), "--out", str(tmp_path), "--formats",
                 "brep", "--torque", "0.02", "--material", "pa12")
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.load(open(tmp_path / "table1_no2" / "report.json"))
    st = rep["strength"]
    assert st["material"]["name"].startswith("PA12")
    assert st["summary"]["torque_Nm"] == 0.02 and 0.99 < st["summary"]["eta_mean"] <= 1.0
