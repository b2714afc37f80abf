"""Teeth that drive (issue 12): tooth sides, generated flanks, the drive simulation.

Measured facts with stated tolerances:

- tooth sides: at every φ, every point of the meshing line between two adjacent meshing
  points lies inside exactly one placed wheel (docs/math.md §3 correction);
- the generated driven flank (core.conjugate) is the boundary of the swept space: it agrees
  with a brute-force scan of the motion, and at zero sliding it contains R21;
- the closed-form contact instant solves the equation of meshing n·v12 = 0;
- the drive simulation on stand-in solids whose rest angles are known in closed form;
- the drive simulation of Table 1 No. 2 at a small K: positive drive both ways, backlash,
  interference and instant ratio errors within the issue's targets.
"""
import math
import os

import numpy as np
import pytest

from conftest import EXAMPLES


def _params(stem, **changes):
    from freecad.linegear.core import load_design
    p = load_design(os.path.join(EXAMPLES, stem + ".toml"))
    return p.replace(**changes) if changes else p


# ---------------------------------------------------------------------------------------------
# core: generated flanks
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("stem", ["table1_no2", "table1_no3", "intersecting_120deg"])
def test_driving_flank_partials_are_the_difference_quotients(stem):
    """The analytic ∂P/∂t and ∂P/∂δ of the (continued) driving flank that the swept-boundary
    Newton uses, against central differences (h = 1e-6: truncation about 1e-9 mm): within
    1e-7 mm/rad relative to the largest, on the arc and on the continuation beyond the tip."""
    from freecad.linegear.core import conjugate as CJ
    p = _params(stem)
    rng = np.random.default_rng(7)
    t = rng.uniform(p.t1s, p.t1e, 200)
    d = rng.uniform(math.pi - 0.5, p.tip_delta + 0.4, 200)
    h = 1e-6
    for which in (1, 2):
        _P, T, D = CJ.driving_profile_point(p, which, t, d, with_dd=True)
        Tn = (CJ.driving_profile_point(p, which, t + h, d)
              - CJ.driving_profile_point(p, which, t - h, d)) / (2 * h)
        Dn = (CJ.driving_profile_point(p, which, t, d + h)
              - CJ.driving_profile_point(p, which, t, d - h)) / (2 * h)
        smooth = np.abs(d - p.tip_delta) > 2 * h          # δ's derivative jumps at the tip
        assert np.abs(T - Tn).max() <= 1e-7 * np.abs(T).max(), (stem, which)
        assert np.abs(D - Dn)[smooth].max() <= 1e-7 * np.abs(D).max(), (stem, which)


def test_contact_instant_solves_the_equation_of_meshing():
    """At the returned driving angle the driving flank point's normal is perpendicular to the
    relative velocity v12 = ez × P + (1/i)·u2 × (P − O2) (to 1e-9 mm/rad)."""
    from freecad.linegear.core import assembly as asm
    from freecad.linegear.core import conjugate as CJ
    for stem in ("table1_no2", "table1_no3", "intersecting_60deg"):
        p = _params(stem)
        f2 = asm.driven_frame(p)
        t = np.linspace(p.t1s, p.t1e, 7)[:, None]
        d = np.linspace(math.pi + p.profile_angle - 0.3, p.tip_delta, 5)[None, :]
        for which in (1, 2):
            P_l = CJ.driving_profile_point(p, which, t, d)
            n_l = CJ.driving_profile_normal(p, which, t, d)
            phi, residual = CJ.contact_angle(p, P_l, n_l, CJ.nominal_angle(p, which, t))
            ok = residual < 0
            c, s = np.cos(phi), np.sin(phi)

            def turn(v):
                return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1],
                                 v[..., 2]], axis=-1)
            P, n = turn(P_l), turn(n_l)
            v12 = np.cross([0.0, 0.0, 1.0], P) + np.cross(f2.axis, P - f2.origin) / p.i
            f = np.einsum("...k,...k->...", n, v12)
            assert ok.sum() > 20
            assert np.abs(f[ok]).max() < 1e-9, (stem, which)


@pytest.mark.parametrize("stem,tol_um", [("table1_no2", 1.0), ("table1_no3", 1.0),
                                         ("intersecting_60deg", 1.0)])
def test_swept_flank_matches_a_brute_force_scan(stem, tol_um):
    """swept_flank's boundary u(θ, h) against a scan of 1001 instants over ±2.5 rad: never
    more than 1 µm inside the scanned boundary (a value beyond it means the scan's coarser
    instants missed the extreme)."""
    from freecad.linegear.core import conjugate as CJ
    p = _params(stem)
    for which in (1, 2):
        thetas = np.linspace(*CJ.flank_azimuths(p, which), 9)
        heights = np.linspace(-p.depth, p.addendum, 7)
        U, _ = CJ.swept_flank(p, which, thetas, heights)
        th, hh = np.meshgrid(thetas, heights, indexing="ij")
        sign = 1.0 if which == 1 else -1.0
        best = np.full(th.shape, -np.inf)
        for chunk in np.array_split(np.linspace(-2.5, 2.5, 1001), 10):
            v = CJ._instant_scan(p, which, th, hh, p.i * th[..., None] + chunk)
            best = np.maximum(best, v.max(axis=-1))
        assert np.isfinite(U).all() and np.isfinite(best).all()
        inside = sign * (sign * best - U)          # > 0: ours short of the scanned boundary
        assert inside.max() <= tol_um * 1e-3, (stem, which, inside.max())


def test_generated_flank_contains_the_contact_curve_at_zero_sliding():
    """Parallel axes with m2 = i·m1 (σ ≡ 0): the generated driven flank passes through R21 —
    u at the pitch height equals n2·t2 within 0.1 µm — and for Table 1 No. 2 (|σ| ≤ 0.0044)
    within 30 µm; the contact moves off the paper's curve as the sliding grows (No. 3)."""
    from freecad.linegear.core import conjugate as CJ
    offsets = {}
    for stem in ("parallel_0deg", "table1_no2", "table1_no3"):
        p = _params(stem)
        w = p.driven
        thetas = np.linspace(w.t_start + 0.1 * (w.t_end - w.t_start), w.t_end, 6)
        U, _ = CJ.swept_flank(p, 1, thetas, np.array([-1e-3, 0.0, 1e-3]))
        offsets[stem] = float(np.abs(U[:, 1] - w.n * thetas).max())
    assert offsets["parallel_0deg"] <= 1e-4, offsets
    assert offsets["table1_no2"] <= 0.03, offsets
    assert offsets["table1_no3"] > offsets["table1_no2"], offsets


# ---------------------------------------------------------------------------------------------
# validation of the new inputs
# ---------------------------------------------------------------------------------------------
BASE = {"name": "t", "pair": {"shaft_angle": 90.0, "ratio": 8.0, "teeth": 2, "m1": 1.5,
                              "n1": 4.0, "cone_angle": 7.0, "m2": 12.0, "height": 16.0}}


@pytest.mark.parametrize("tooth,param", [
    ({"addendum": 0.0}, "addendum"),
    ({"addendum": 0.5}, "addendum"),           # above 0.8·r·(1 − sin φ) for r ≈ 0.63
    ({"addendum": 0.2, "dedendum": 0.2}, "dedendum"),
    ({"dedendum": 5.0}, "dedendum"),
    ({"backlash": -0.01}, "backlash"),
    ({"backlash": 10.0}, "backlash"),
    ({"driven_flanks": "carved"}, "driven_flanks"),
])
def test_tooth_heights_and_backlash_are_validated(tooth, param):
    from freecad.linegear.core import DesignError, from_design
    d = dict(BASE, tooth=tooth)
    with pytest.raises(DesignError) as e:
        from_design(d)
    assert e.value.parameter.endswith(param), str(e.value)
    assert "allowed" in str(e.value)


def test_old_depth_key_reads_as_dedendum():
    from freecad.linegear.core import from_design
    p = from_design(dict(BASE, tooth={"depth": 0.4}))
    assert p.depth == pytest.approx(0.4)
    assert p.to_design()["tooth"]["dedendum"] == pytest.approx(0.4)


def test_backlash_angle_follows_the_normal_backlash():
    """β = j / lever at mid-range; the lever is the distance the contact normal moves per
    radian of the driven wheel (≈ the driven meshing radius times the normal's circumferential
    part)."""
    from freecad.linegear.core import from_design
    p0 = from_design(BASE)
    p = from_design(dict(BASE, tooth={"backlash": 0.05}))
    assert p0.backlash_angle == 0.0
    assert p.backlash_angle == pytest.approx(0.05 / p.backlash_lever)
    assert 5.0 < p.backlash_lever < 30.0


# ---------------------------------------------------------------------------------------------
# model: built teeth
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def no2_wheels(fc):
    from freecad.linegear.model import shapes
    p = _params("table1_no2")
    return p, {j: shapes.build_wheel(p, j) for j in (1, 2)}


def test_teeth_interleave_along_the_meshing_line(no2_wheels, fc):
    """Every point of the meshing line halfway between two adjacent meshing points lies inside
    exactly one placed wheel: driven teeth fill the driving spaces (§3 correction)."""
    from freecad.linegear.core import assembly as asm
    from freecad.linegear.model import shapes
    p, solids = no2_wheels
    for phi in np.linspace(p.t1s, p.t1s + 2 * math.pi / p.N1, 7)[:-1]:
        placed = []
        for j in (1, 2):
            s = solids[j].copy()
            s.Placement = shapes.wheel_placement(p, j, phi)
            placed.append(s)
        ts = sorted(t for (_c, _k, t, _pt) in asm.contact_places(p, phi))
        # both flank pairs are in mesh at every φ, one or two teeth each (a curve span of
        # 4.03 rad against a pitch of π): 2 to 4 meshing points, one gap or more between them
        assert len(ts) >= 2, (phi, ts)
        for a, b in zip(ts[:-1], ts[1:]):
            q = asm.meshing_point(p, 0.5 * (a + b))
            inside = [s.isInside(fc.Vector(*q), 1e-7, True) for s in placed]
            assert sum(inside) == 1, (phi, a, b, inside)


def test_tooth_tops_stand_out_of_the_pitch_cone(no2_wheels, fc):
    """Material an addendum above the pitch cone in the middle of each tooth (just below the
    tip), none just above the tip; the root a dedendum below it."""
    from freecad.linegear.core import geometry as G
    p, solids = no2_wheels
    for j, s in solids.items():
        w = p.wheel(j)
        tm = 0.5 * (w.t_start + w.t_end)
        f = G.frame(w, tm)
        mid = G.rot_z(0.5 * w.k * w.phiFR * (1 if j == 1 else -1))
        c = G.contact_curve(w, tm)
        for k in range(w.N):
            rot = G.tooth_rotation(w, k) @ mid
            below_tip = rot @ (c - (p.addendum - 1e-3) * f.x)
            above_tip = rot @ (c - (p.addendum + 1e-3) * f.x)
            assert s.isInside(fc.Vector(*below_tip), 1e-9, False), (j, k)
            assert not s.isInside(fc.Vector(*above_tip), 1e-9, False), (j, k)


# ---------------------------------------------------------------------------------------------
# the drive simulation
# ---------------------------------------------------------------------------------------------
def test_drive_simulation_on_a_sphere_in_a_slot(fc):
    """Stand-ins with closed-form rest angles: the driving 'wheel' is a sphere of radius ρ, the
    driven one a disc with a wedge slot between the planes at azimuths α1, α2 through its axis.
    With the sphere centre at (R, θX) in the driven frame (at the nominal driven angle), the
    sphere touches the walls when the driven wheel is turned by δ = θX − α1 − asin(ρ/R)
    (δ_max) or δ = θX − α2 + asin(ρ/R) (δ_min); backlash (α2 − α1) − 2·asin(ρ/R)."""
    import Part
    from freecad.linegear.core import assembly as asm
    from freecad.linegear.model import drive
    p = _params("table1_no2")
    f2 = asm.driven_frame(p)
    R0, z0, rho = 14.0, -1.0, 0.8
    alpha1, alpha2 = -0.09, 0.11
    # the sphere: centre (R0, 0, z0) in the driven frame at φ = 0, as a driving-frame point
    c1 = f2.origin + f2.rotation @ np.array([R0, 0.0, z0])
    sphere = Part.makeSphere(rho, fc.Vector(*c1))
    disc = Part.makeCylinder(R0 + 4.0, 4.0, fc.Vector(0, 0, z0 - 2.0))
    wedge = Part.makePolygon([fc.Vector(0, 0, 0),
                              fc.Vector((R0 + 6) * math.cos(alpha1), (R0 + 6) * math.sin(alpha1), 0),
                              fc.Vector((R0 + 6) * math.cos(alpha2), (R0 + 6) * math.sin(alpha2), 0),
                              fc.Vector(0, 0, 0)])
    slot = Part.Face(wedge).extrude(fc.Vector(0, 0, 6.0))
    slot.translate(fc.Vector(0, 0, z0 - 3.0))
    driven = disc.cut(slot)
    sim = drive.DriveSimulator(p, {1: sphere, 2: driven})
    for phi in (0.0, 0.02, -0.03):
        # sphere centre in the driven frame at the nominal driven angle
        d1 = asm.driving_placement(p, phi)
        d2 = asm.driven_placement(p, phi)
        xd = d2.rotation.T @ (d1.apply(c1) - d2.origin)
        Rx, thx = math.hypot(xd[0], xd[1]), math.atan2(xd[1], xd[0])
        want_max = thx - alpha1 - math.asin(rho / Rx)
        want_min = thx - alpha2 + math.asin(rho / Rx)
        got = sim.rest_angles(phi)
        assert got["max"] == pytest.approx(want_max, abs=2e-6), phi
        assert got["min"] == pytest.approx(want_min, abs=2e-6), phi
        if phi == 0.0:
            _walk_reaches_the_touch(sim, phi, got["max"], c1, rho)
        assert got["max"] - got["min"] == pytest.approx(alpha2 - alpha1
                                                        - 2 * math.asin(rho / Rx), abs=4e-6)


def _walk_reaches_the_touch(sim, phi, delta, centre, rho, level=1e-4):
    """The exact contact measure's walk on a face (drive.DriveSimulator._walk_to_touch): the
    sphere rests on the slot wall at the foot T of its centre on the wall; from a wall point
    0.3 mm from T the walk down the gap's gradient stops where the gap first reaches
    ``level``: at √(2ρ·level + level²) from T (12.65 µm for ρ = 0.8 mm and 0.1 µm), to
    0.3 µm."""
    R, c = sim.driven_to_driving(phi, delta)
    xs = R.T @ (np.asarray(centre) - c)               # sphere centre, driven frame
    from freecad.linegear.model.drive import _fv, _vec
    planes = [f for f in sim.wheels[2].Faces if f.Surface.__class__.__name__ == "Plane"]
    face = min(planes, key=lambda f: f.distToShape(__import__("Part").Vertex(_fv(xs)))[0])
    uv = face.Surface.parameter(_fv(xs))
    T = _vec(face.Surface.value(*uv))
    assert np.linalg.norm(xs - T) == pytest.approx(rho, abs=2e-5)     # it rests on this wall
    radial = np.array([T[0], T[1], 0.0]) / math.hypot(T[0], T[1])
    start = T + 0.3 * radial
    uv0 = face.Surface.parameter(_fv(start))
    gap0, _x = sim._gap(R, c, face, np.array(uv0))
    assert gap0 == pytest.approx(math.sqrt(rho ** 2 + 0.09) - rho, abs=1e-6)
    got = sim._walk_to_touch(R, c, face, np.array(uv0), gap0, level)
    assert got is not None
    want = math.sqrt(2 * rho * level + level ** 2)
    assert np.linalg.norm(got - T) == pytest.approx(want, abs=3e-4)
    assert np.dot(got - T, radial) > 0                # on the start's side of T


@pytest.fixture(scope="module")
def no2_drive(no2_wheels):
    from freecad.linegear.model import drive
    p, solids = no2_wheels
    return drive.drive(p, steps=4, wheels=solids, confirm=True)


def test_table1_no2_drives_both_ways(no2_drive):
    """Issue 12's targets at K = 4: positive drive at every position in both senses;
    backlash within ±0.5 mrad of the driven wheel; interference ≤ 1e-3 mm³ (exact signed
    distances of the samples); instant ratio errors ≤ 0.05 %, error of the mean ≤ 0.01 %; the driven
    wheel turned by a quarter pitch collides (the B-rep drive test)."""
    r = no2_drive
    assert r["positive_drive"]
    assert r["verdict"].startswith("drives: yes"), r["verdict"]
    assert -5e-4 <= r["backlash_min"] <= r["backlash_max"] <= 5e-4
    assert r["interference_max"] <= 1e-3
    for sense in ("forward", "reverse"):
        assert r[sense]["max_rel_error"] <= 5e-4, (sense, r[sense])
        assert r[sense]["mean_rel_error"] <= 1e-4, (sense, r[sense])
    d = r["confirm"]["drive_test"]
    assert d["volume_ahead"] > 1e-3 and d["volume_behind"] > 1e-3


def test_table1_no2_touches_at_the_meshing_point(no2_drive):
    """Issue 12's contact target, on the B-rep: at every position and in both senses the
    touch lies within 10 µm of an analytic meshing point of the carrying flank pair (No. 2:
    |σ| ≤ 0.0044 everywhere); there the driven flank passes within 1 µm of the meshing point
    and the gap to the driving flank is below 1 µm."""
    for row in no2_drive["rows"]:
        for sense in ("forward", "reverse"):
            c = row[f"contact_{sense}"]
            places = [e for e in c["places"] if "offset_mm" in e]
            assert places, (row["phi"], sense, c)
            best = min(places, key=lambda e: e["offset_mm"])
            assert best["sigma"] <= 0.005
            assert best["offset_mm"] <= 0.010, (row["phi"], sense, best)
            assert best["foot_mm"] <= 1e-3 and abs(best["gap_at_foot_mm"]) <= 1e-3, best
            assert c["offset"] == best["offset_mm"]


def test_table1_no2_with_backlash_measures_the_design_backlash(fc):
    """Issue 12's backlash target: with a normal backlash j = 0.05 mm (β = j / lever, 3.40
    mrad of the driven wheel) the backlash measured from the solids lies within 1 % of β at
    every position (the target asks 10 %; measured at K = 24: 3.390–3.400 mrad), both senses
    drive, nothing interferes, the rests sit β/2 either side of the nominal, and each
    sense's transmission error varies by at most 8 µrad over the cycle, as without backlash
    (measured 4 µrad, K = 24: 0.025 % instant ratio error).  A rest 1.7 mrad from where the
    touch angles were linearised is measured again from there: before, the distance's second
    order left the rests up to 40 µrad early (3.31–3.37 mrad, 15 µrad spread at these
    positions, 0.24 % instant ratio error at K = 24)."""
    from freecad.linegear.model import drive
    p = _params("table1_no2").replace(backlash=0.05)
    r = drive.drive(p, steps=4, confirm=False)
    beta = p.backlash_angle
    assert beta == pytest.approx(3.397e-3, rel=1e-3)
    assert r["positive_drive"] and r["interference_max"] <= 1e-9
    for row in r["rows"]:
        assert abs(row["backlash"] - beta) <= 0.01 * beta, (row["phi"], row["backlash"], beta)
        assert row["delta_forward"] == pytest.approx(beta / 2, rel=0.01)
        assert row["delta_reverse"] == pytest.approx(-beta / 2, rel=0.01)
    for key in ("delta_forward", "delta_reverse"):
        rests = [row[key] for row in r["rows"]]
        assert max(rests) - min(rests) <= 8e-6, (key, rests)


def test_predicted_recording_analyses_to_the_design_ratio(no2_drive, tmp_path):
    """The drive result as a rig recording (linegear drive --csv): rig analyze finds the design
    ratio forward and in reverse (the CAD model's predicted Fig. 10)."""
    from freecad.linegear.cli.drive_cmd import write_predicted_recording
    from freecad.linegear.rig.analysis import FORWARD, REVERSE, instant_ratio
    from freecad.linegear.rig.recording import read_recording
    path = write_predicted_recording(no2_drive, str(tmp_path / "pred.csv"), 30.0)
    a = instant_ratio(read_recording(path), 8.0)
    for sense in (FORWARD, REVERSE):
        d = a.stats[sense]
        assert d is not None and d.n > 10, sense
        assert abs(d.rel_error_mean) < 1e-3, (sense, d)


def test_generated_faces_lie_on_the_swept_boundary(no2_wheels, fc):
    """Points inside the driven wheel's generated flank faces (every tooth) lie on the core's
    swept boundary u(θ, h) (core.conjugate.swept_flank, turned to the tooth and thinned by the
    backlash): the B-rep carries the generated flank.  The faces interpolate the boundary on
    shapes.GENERATED_GRID (30 azimuths × 13 heights) and are pushed into the tooth where they
    stood in the swept space: at most 0.2 µm in it (the check allows 0.1 µm at its points), at
    most 5 µm below it — where the boundary has a crease (two generating sheets meet) no
    smooth face follows it, and it rounds the crease off on the tooth's side (measured 4.2 µm;
    a fifth of the 25 µm of the paper's SLA prints)."""
    from freecad.linegear.core import conjugate as CJ
    from freecad.linegear.core import geometry as G
    p, solids = no2_wheels
    w = p.driven
    s = solids[2]
    proud = low = 0.0
    checked = 0
    for f in s.Faces:
        if "BSpline" not in type(f.Surface).__name__:
            continue
        u0, u1, v0, v1 = f.ParameterRange
        pts = [f.valueAt(u0 + a * (u1 - u0), v0 + b * (v1 - v0))
               for a in np.linspace(0.1, 0.9, 5) for b in np.linspace(0.2, 0.8, 3)
               if f.isPartOfDomain(u0 + a * (u1 - u0), v0 + b * (v1 - v0))]
        if not pts:
            continue
        q = np.array([[v.x, v.y, v.z] for v in pts])
        # which tooth and flank: undo the tooth rotation that brings the face to tooth 0
        best = None
        for k in range(w.N):
            for which in (1, 2):
                back = (G.tooth_rotation(w, k) @ CJ.driven_flank_turn(p, which)).T
                ql = q @ back.T
                th = np.arctan2(ql[:, 1], ql[:, 0])
                u, h = CJ.halfplane_coords(w, ql)
                lo, hi = CJ.flank_azimuths(p, which)
                if not ((th > lo - 0.05) & (th < hi + 0.05)).all():
                    continue
                cu = CJ.contact_u(p, which, th)
                if np.abs(u - cu).max() > 0.5 * p.s2:
                    continue
                U = np.array([CJ.swept_flank(p, which, np.array([a]), np.array([b]))[0][0, 0]
                              for a, b in zip(th, h)])
                # > 0: the face stands in the swept space (the driving teeth would cut it)
                inside = (1.0 if which == 1 else -1.0) * (U - u)
                d = float(np.abs(inside).max())
                if best is None or d < best[0]:
                    best = (d, float(inside.max()), float(-inside.min()))
        assert best is not None
        proud, low = max(proud, best[1]), max(low, best[2])
        checked += 1
    assert checked >= 2 * w.N
    print(f"generated faces: at most {1e3 * proud:.3f} µm in the swept space, "
          f"{1e3 * low:.3f} µm below its boundary")
    assert proud <= 2e-4, proud
    assert low <= 5e-3, low


def _generated_face(p, which):
    """(face, meta) of a generated flank as built: the meta whose U the checks pushed."""
    from freecad.linegear.model import shapes as S
    captured = {}
    real = S.generated_flank_grid

    def capture(params, wh, with_meta=False):
        out = real(params, wh, with_meta)
        if with_meta:
            captured["meta"] = out[1]        # generated_flank_face pushes this one's U
        return out
    S.generated_flank_grid = capture
    try:
        face = S.generated_flank_face(p, which)
    finally:
        S.generated_flank_grid = real
    return face, captured["meta"]


def _inside_swept_space(p, which, face, meta, points):
    """How far [mm] the face's points at (cell j, cell l, fraction a along θ, b along h)
    stand in the swept space (> 0: the driving teeth would cut them), with their (θ, h)."""
    from freecad.linegear.core import conjugate as CJ
    from freecad.linegear.model import shapes as S
    j0, _j1, l0, _l1 = meta["computed"]
    surf = face.Surface
    us, vs = S._node_parameters(surf, S._grid_points(p, which, meta))
    back = CJ.driven_flank_turn(p, which).T
    feet = np.array([[c.x, c.y, c.z] for c in (
        surf.value(float(us[j] + a * (us[j + 1] - us[j])), float(vs[l] + b * (vs[l + 1] - vs[l])))
        for j, l, a, b in points)]) @ back.T
    th = np.arctan2(feet[:, 1], feet[:, 0])
    u, h = CJ.halfplane_coords(p.driven, feet)
    P = meta["phi"]
    centres = np.array([[P[j - j0, l - l0], P[j + 1 - j0, l - l0], P[j - j0, l + 1 - l0],
                         P[j + 1 - j0, l + 1 - l0]] for j, l, _a, _b in points])
    U, _ = CJ.swept_near(p, which, th, h, centres)
    return (1.0 if which == 1 else -1.0) * (U - u), th, h


def test_generated_tip_edge_stays_out_of_the_swept_space(fc):
    """The tip edge of a generated driven flank (its top node row, where a driving flank that
    slides much meets the driven tooth) stands at most 0.25 µm into the swept space between
    its nodes over the meshing range: the conservative check looks at the edge too (120°
    example, flank 2: 0.63 µm in before, the reverse rest at φ = 2.09 came 39 µrad early on
    it).  Measured at the eighths of every top cell's edge (0.21 µm); GENERATED_CHECK
    (0.1 µm) holds at its quarters, where the check looks."""
    p = _params("intersecting_120deg")
    w = p.driven
    face, meta = _generated_face(p, 2)
    j0, j1, l0, l1 = meta["computed"]
    pts = [(j, l1 - 2, a, 1.0) for j in range(j0, j1 - 1) for a in (0.125, 0.375, 0.625, 0.875)]
    inside, th, h = _inside_swept_space(p, 2, face, meta, pts)
    assert np.allclose(h, p.addendum, atol=1e-6)      # the top node row is the tip
    meshing = (th >= w.t_start + p.phi2FR) & (th <= w.t_end + p.phi2FR) & np.isfinite(inside)
    assert meshing.sum() > 60
    assert float(inside[meshing].max()) <= 2.5e-4, float(inside[meshing].max())


def test_generated_flank_stays_out_of_the_swept_space_at_its_creases(fc):
    """Where the swept boundary has a crease (the generating instant jumps by more than
    shapes.CREASE_JUMP between two heights: one sheet takes over from another), the face
    rounds it off on the tooth's side and stands at most 0.2 µm in the swept space beside it,
    at 10 × 10 points of the cells at the crease and above and below it, over the meshing
    range (Table 1 No. 3, flank 1: 0.6 µm in at a quarter cell before, which the cell's
    middle missed; the forward rest at φ = 0.65 came 17 µrad early on it)."""
    from freecad.linegear.model import shapes as S
    p = _params("table1_no3")
    w = p.driven
    face, meta = _generated_face(p, 1)
    j0, j1, l0, l1 = meta["computed"]
    creases = S._creases(meta["phi"])
    assert len(creases) >= 5
    fr = (np.arange(10) + 0.5) / 10
    cells = {(j + j0, l + l0 + dl) for j, l in creases for dl in (-1, 0, 1)}
    pts = [(j, l, a, b) for j, l in sorted(cells) if j0 <= j < j1 - 1 and l0 <= l < l1 - 1
           for a in fr for b in fr]
    inside, th, h = _inside_swept_space(p, 1, face, meta, pts)
    # over the meshing range, down to where the driving tip reaches (the root below it is
    # generated by the tip's virtual continuation)
    meshing = (th >= w.t_start) & (th <= w.t_end) & (h >= -p.addendum) & np.isfinite(inside)
    assert meshing.sum() > 300
    assert float(inside[meshing].max()) <= 2e-4, float(inside[meshing].max())


def test_warm_projection_agrees_with_occ(no2_wheels, fc):
    """Samples.project_from (Gauss–Newton from a nearby foot) gives the signed distance and
    normal that OCC's global projection gives (Samples.exact), to 1e-9 mm, on every flank
    face of the driving wheel, for points 5 µm either side of the face started 0.05 mm off."""
    from freecad.linegear.model import drive as dr
    p, solids = no2_wheels
    s1 = dr.Samples(solids[1])
    checked = 0
    for k, f in enumerate(s1.faces):
        if "BSpline" not in type(f.Surface).__name__:
            continue
        u0, u1, v0, v1 = f.ParameterRange
        for a, b, off in ((0.3, 0.4, 5e-3), (0.6, 0.7, -5e-3)):
            u, v = u0 + a * (u1 - u0), v0 + b * (v1 - v0)
            x = f.Surface.value(u, v)
            n = f.normalAt(u, v)
            q = np.array([x.x + off * n.x, x.y + off * n.y, x.z + off * n.z])
            su = f.Surface.getDN(u, v, 1, 0).Length
            sd, _foot, normal, _on = s1.exact(k, q)
            got = s1.project_from(k, q, (u + 0.05 / su, v))
            assert got is not None
            assert abs(got[0] - sd) < 1e-9 and abs(got[0] - off) < 1e-7, (k, got[0], sd)
            assert np.linalg.norm(got[1] - normal) < 1e-6
            checked += 1
    assert checked >= 4


def test_rest_at_a_handover_agrees_with_occ(fc):
    """60° example, φ = 0.524, reverse: one tooth pair carries, its meshing point at the end
    of the contact curve.  The touch angle's valley along the contact line is deepest
    0.12–0.17 mm from the meshing point, between samples: refined from the limiting sample
    alone the rest came 40 µrad late (0.094 % instant ratio error).  OCC's distance between
    the carrying flank faces must say the same as the simulator: overlapping 10 µrad on the
    jammed side of the reverse rest, apart 10 µrad on the free side."""
    import FreeCAD
    import Part
    from freecad.linegear.core import assembly as asm
    from freecad.linegear.model import drive as dr
    from freecad.linegear.model import shapes as S
    p = _params("intersecting_60deg")
    phi = p.t1s + 2 * math.pi / p.N1 * 4 / 24
    sim = dr.DriveSimulator(p)
    rest = sim.rest_angles(phi)["min"]
    assert rest is not None
    m = [pt for c, _k, _t, pt in asm.contact_places(p, phi) if c == 2]
    assert len(m) == 1                        # one pair carries in reverse here
    v = Part.Vertex(FreeCAD.Vector(*m[0]))
    a = sim.wheels[1].copy()
    a.Placement = S.wheel_placement(p, 1, phi)
    fa = min(a.Faces, key=lambda f: f.distToShape(v)[0])

    def gap(delta):
        b = sim.wheels[2].copy()
        turn = FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), math.degrees(delta))
        b.Placement = S.wheel_placement(p, 2, phi).multiply(
            FreeCAD.Placement(FreeCAD.Vector(), turn))
        fb = min(b.Faces, key=lambda f: f.distToShape(v)[0])
        return fa.distToShape(fb)[0]
    assert gap(rest - 1e-5) < 1e-9            # overlapping: the reverse rest is no later
    assert gap(rest + 1e-5) > 2e-5            # apart by ≥ 0.02 µm: and no earlier


def test_swept_driven_flanks_carry_the_paper_curves(fc):
    """driven_flanks = "swept": the driven wheel is the paper's arc sweep on the corrected
    side; R21 and R22 of every tooth lie on its faces within 1e-4 mm."""
    import Part
    from freecad.linegear.core import geometry as G
    from freecad.linegear.model import shapes
    p = _params("table1_no2", driven_flanks="swept")
    s = shapes.build_wheel(p, 2)
    assert s.isValid()
    assert {shapes.FLANK_METHOD[(2, 1)], shapes.FLANK_METHOD[(2, 2)]} == {"sweep"}
    w = p.driven
    faces = [f for f in s.Faces if "BSpline" in type(f.Surface).__name__]
    t = np.linspace(w.t_start, w.t_end, 7)[1:-1]
    for k in range(0, w.N, 5):
        for which in (1, 2):
            for q in G.contact_curve(w, t, which) @ G.tooth_rotation(w, k).T:
                v = Part.Vertex(fc.Vector(*q))
                d = min(f.distToShape(v)[0] for f in faces)
                assert d <= 1e-4, (k, which, d)


def test_folded_generated_flanks_fall_back_to_the_swept_flanks_and_say_so(fc):
    """Table 1 No. 2 with t_start = −2 (r = 0.22 mm near the driving cone's apex): the
    generated driven flanks intersect themselves (OCC's BOP check), so no valid solid has them;
    the driven wheel is built from the paper's swept flanks instead, quickly (not by the split
    path, which took minutes to fail), and the build says why."""
    from freecad.linegear.core import from_design
    from freecad.linegear.model import shapes
    p = from_design({"name": "No. 2 near the apex", "pair": {
        "shaft_angle": 90.0, "ratio": 8.0, "teeth": 2, "m1": 1.5, "n1": 4.0, "cone_angle": 7.0,
        "m2": 12.0, "t_start": -2.0, "height": 16.0}})
    assert p.driven_flanks == "generated"
    assert shapes._folded(shapes._cutting_flanks(p, 2))
    s = shapes.build_wheel(p, 2)
    assert s.isValid() and len(s.Solids) == 1 and s.Volume > 0
    assert shapes.WHEEL_METHOD[2] == "teeth, swept flanks"
    assert "fold over themselves" in shapes.FALLBACK_NOTE[2]
    assert shapes.flanks_built(p, 2) == "swept, not generated: " + shapes.FALLBACK_NOTE[2]
    swept = shapes.build_wheel(p.replace(driven_flanks="swept"), 2)
    assert s.Volume == pytest.approx(swept.Volume, rel=1e-9)
    # the default design's generated flanks are not folded and are used
    q = _params("table1_no2")
    assert not shapes._folded(shapes._cutting_flanks(q, 2))
    shapes.build_wheel(q, 2)
    assert shapes.WHEEL_METHOD[2] == "teeth" and 2 not in shapes.FALLBACK_NOTE
    assert shapes.flanks_built(q, 2) == "generated" and shapes.flanks_built(q, 1) == "swept"
