"""Exact B-rep geometry of a line-gear pair (FreeCAD App + Part only, no document needed).

Public functions (used by the document features, the exporter and the mesh check):

- ``curve_bsplines(params, j)`` -> {name: Part.BSplineCurve}: the contact curves R_j1, R_j2
  and the tooth-thickness auxiliary curves R_j1c, R_j2c of tooth 0 over the meshing range,
  in the wheel's own curve frame (Eq. 9, 16, 23).
- ``build_flank(params, j, which)`` -> Part.Shell: the flank Σ_j1 / Σ_j2 of tooth 0, swept the
  paper's way (§1.2): the arc profile in the normal plane of the contact curve, swept along the
  contact curve with the auxiliary curve as the steering ("X vector") curve.
- ``build_wheel(params, j)`` -> Part.Solid: wheel j in its own curve frame (z = its axis).
- ``wheel_placement(params, j, phi)`` -> FreeCAD.Placement of wheel j at meshing angle φ in the
  fixed assembly frame of line-gear-math.md §4.
- ``build_pair_shapes(params, phi=0)`` -> (driving, driven) solids placed in the assembly frame.

Construction of a wheel (all in its curve frame):

1. The blank W0 is the solid of revolution of the body profile (``core.geometry.body_profile``)
   plus the tooth ring: the band between the top cone Σ_j3 (through the contact curves) and the
   root cone (the top cone offset inwards by the depth), over the meshing range extended by the
   body margin along the generatrix.  The ring's ends are perpendicular to the generatrix
   (planes for θ = 0, cylinders for θ = 90°, cones in between): the teeth end flush there.
2. The two flanks of one tooth are swept slightly beyond the blank on every side (above the top,
   below the root, past both ends), so that they cut the ring transversally.
3. Fundamental sector: one general fuse splits body and ring by the two flanks of tooth 0 and
   by two helicoidal surfaces S, Rot(k·2π/N)·S through the middles of the neighbouring spaces
   (``_sector_surface``).  The body sector plus tooth 0 (the spaces dropped; faces shared by
   the two pieces, internal faces and faces on S left out) is rotated N times — geometry
   rotated, no locations — and the copies are sewn into one closed shell: no boolean per
   tooth.  N = 1, or if the sector fails: the whole ring split by all 2N flanks (slow).
4. One-edge open wires left on end faces by the flank extensions are removed (meshable).
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Dict, Tuple

import numpy as np

import FreeCAD
import Part

from ..core import geometry as G
from ..core.assembly import driven_placement, driving_placement
from ..core.params import PairParameters

V = FreeCAD.Vector

CURVE_TOLERANCE = 1e-6          # mm, B-spline approximation of the analytic curves
CURVE_DEGREE = 8
CURVE_SAMPLES = 161             # analytic points fed to the approximation
CURVE_NAMES = ("R1", "R2", "R1c", "R2c")   # first/second contact curve, first/second aux curve
SEW_TOLERANCE = 1e-6           # mm, joining the rotated sector copies
BUILD_COUNT = Counter()         # wheel solids built per wheel index (tests: "only moved")


# ---------------------------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------------------------
def _vectors(points):
    return [V(float(q[0]), float(q[1]), float(q[2])) for q in np.asarray(points)]


def bspline_through(points, tolerance=CURVE_TOLERANCE) -> Part.BSplineCurve:
    """Low-pole B-spline approximating analytic points (chord-length parameters)."""
    c = Part.BSplineCurve()
    c.approximate(Points=_vectors(points), DegMax=CURVE_DEGREE, Tolerance=tolerance)
    return c


def matrix3(rot) -> FreeCAD.Matrix:
    """FreeCAD.Matrix of a 3×3 rotation (numpy)."""
    r = np.asarray(rot, dtype=float)
    return FreeCAD.Matrix(r[0, 0], r[0, 1], r[0, 2], 0.0,
                          r[1, 0], r[1, 1], r[1, 2], 0.0,
                          r[2, 0], r[2, 1], r[2, 2], 0.0,
                          0.0, 0.0, 0.0, 1.0)


def placement_of(pl) -> FreeCAD.Placement:
    """FreeCAD.Placement of a core ``Placement`` (origin + rotation)."""
    m = matrix3(pl.rotation)
    m.A14, m.A24, m.A34 = (float(v) for v in pl.origin)
    return FreeCAD.Placement(m)


def _rotated(shape, rot):
    """A copy rotated in its geometry (copy=True: no TopLoc location on the result)."""
    s = shape.copy()
    s.transformShape(matrix3(rot), True)
    return s


def _half_plane_point(rho_z):
    return V(float(rho_z[0]), 0.0, float(rho_z[1]))


# ---------------------------------------------------------------------------------------------
# curves
# ---------------------------------------------------------------------------------------------
def analytic_curve(params: PairParameters, j: int, name: str, t):
    """Analytic points of curve ``name`` (see CURVE_NAMES) of wheel j at parameters t."""
    w = params.wheel(j)
    if name == "R1":
        return G.contact_curve(w, t, 1)                                   # Eq. 9
    if name == "R2":
        return G.contact_curve(w, t, 2)                                   # Eq. 16
    if name == "R1c":
        return G.aux_curve(w, t, params.r, params.profile_angle, 1)       # Eq. 23
    if name == "R2c":
        return G.aux_curve(w, t, params.r, params.profile_angle, 2)       # Eq. 23
    raise KeyError(name)


def curve_bspline(params: PairParameters, j: int, name: str, t0=None, t1=None):
    w = params.wheel(j)
    t0 = w.t_start if t0 is None else t0
    t1 = w.t_end if t1 is None else t1
    t = np.linspace(t0, t1, CURVE_SAMPLES)
    return bspline_through(analytic_curve(params, j, name, t))


def curve_bsplines(params: PairParameters, j: int) -> Dict[str, Part.BSplineCurve]:
    """Contact and auxiliary curves of tooth 0 of wheel j over the meshing range."""
    return {name: curve_bspline(params, j, name) for name in CURVE_NAMES}


# ---------------------------------------------------------------------------------------------
# flanks (the paper's sweep)
# ---------------------------------------------------------------------------------------------
def _flank_extension(params: PairParameters, j: int):
    """(Δt before t_start, Δt after t_end, δ below the root, δ above the top) of the cutting
    flanks: just enough to cross the ring ends, the root and the top transversally."""
    w = params.wheel(j)
    r, phi = params.r, params.profile_angle
    hmax = r * (1.0 + math.sin(phi))
    d_below = params.depth + 0.5 * (hmax - params.depth)
    delta_root_ext, delta_top = G.flank_delta_range(r, phi, d_below)
    if hmax - params.depth < 1e-3 * r:
        delta_root_ext = math.pi / 2.0        # the arc already reaches its deepest point
    delta_top_ext = delta_top + 0.25 * (math.pi / 2.0 - phi)
    # a profile point sits r(cos φ + cos δ)·kv off the spine; kv·g = −m'/v, |m'/v| < 1, so
    # along the generatrix the profile reaches r(1 − cos φ) ahead of and r·cos φ behind it
    pad = 0.1 * params.depth + 1e-3
    dt_start = (params.margin + r * (1.0 - math.cos(phi)) + pad) / w.n
    dt_end = (params.margin + r * math.cos(phi) + pad) / w.n
    return dt_start, dt_end, delta_root_ext, delta_top_ext


FLANK_METHOD = {}               # (j, which) -> "sweep" or "approximation" of the last build


def build_flank(params: PairParameters, j: int, which: int, t0=None, t1=None,
                delta0=None, delta1=None, method="sweep") -> Part.Shape:
    """Flank Σ_jw of tooth 0 over t ∈ [t0, t1], δ ∈ [delta0, delta1] (default: the meshing
    range, root to top).

    ``method="sweep"`` (the paper's way, §1.2): the arc profile in the normal plane of the
    contact curve R_jw, swept along R_jw with the auxiliary curve R_jwc as the steering
    ("X vector") curve.  ``method="approximation"``: a B-spline surface through a grid of the
    analytic Σ (Eq. 24), used only where OCC cannot build the sweep (the extension of a flank
    very near a wheel axis)."""
    w = params.wheel(j)
    r, phi = params.r, params.profile_angle
    t0 = w.t_start if t0 is None else t0
    t1 = w.t_end if t1 is None else t1
    d_root, d_top = G.flank_delta_range(r, phi, params.depth)
    delta0 = d_root if delta0 is None else delta0
    delta1 = d_top if delta1 is None else delta1
    if method == "approximation":
        return _flank_approximation(params, j, which, t0, t1, delta0, delta1)
    cname, aname = ("R1", "R1c") if which == 1 else ("R2", "R2c")
    spine = curve_bspline(params, j, cname, t0, t1)
    # the steering curve must cross every normal plane of the spine: extend it a little
    ext = 0.02 * (t1 - t0)
    aux = curve_bspline(params, j, aname, t0 - ext, t1 + ext)
    deltas = np.array([delta0, 0.5 * (delta0 + delta1), delta1])
    arc_pts = G.flank_surface(w, np.full(3, t0), deltas, r, phi, which)    # Eq. 24
    arc = Part.Arc(*_vectors(arc_pts))
    ps = Part.BRepOffsetAPI.MakePipeShell(Part.Wire(spine.toShape()))
    ps.setAuxiliarySpine(Part.Wire(aux.toShape()), False, 0)
    ps.add(Part.Wire(arc.toShape()), False, False)
    ps.build()
    return ps.shape()


def _flank_approximation(params, j, which, t0, t1, delta0, delta1):
    w = params.wheel(j)
    n_t = max(25, int(math.ceil((t1 - t0) / 0.1)) + 1)
    t = np.linspace(t0, t1, n_t)
    d = np.linspace(delta0, delta1, 9)
    grid = G.flank_surface(w, t[:, None], d[None, :], params.r, params.profile_angle, which)
    surf = Part.BSplineSurface()
    surf.approximate(Points=[_vectors(row) for row in grid], DegMax=8, Continuity=2,
                     Tolerance=1e-5)
    return Part.Shell([Part.Face(surf)])


def _cutting_flanks(params: PairParameters, j: int):
    w = params.wheel(j)
    dt0, dt1, d0, d1 = _flank_extension(params, j)
    out = []
    for which in (1, 2):
        args = (params, j, which, w.t_start - dt0, w.t_end + dt1, d0, d1)
        try:
            out.append(build_flank(*args))
            FLANK_METHOD[(j, which)] = "sweep"
        except Part.OCCError:
            out.append(build_flank(*args, method="approximation"))
            FLANK_METHOD[(j, which)] = "approximation"
    return out


# ---------------------------------------------------------------------------------------------
# body and ring
# ---------------------------------------------------------------------------------------------
def _ring_profile(params: PairParameters, j: int):
    """(ρ, z) quad of the tooth ring: top cone to root cone, meshing range ± margin."""
    w = params.wheel(j)
    st, ct = math.sin(w.theta), math.cos(w.theta)
    gdir = np.array([st, -ct])             # generatrix in the half-plane
    inward = np.array([-ct, -st])          # x in the half-plane
    a = G.profile_point(w, w.t_start, 0.0) - params.margin * gdir
    b = G.profile_point(w, w.t_end, 0.0) + params.margin * gdir
    return [a, b, b + params.depth * inward, a + params.depth * inward]


def _planar_face(poly):
    pts = [_half_plane_point(q) for q in poly]
    pts.append(pts[0])
    return Part.Face(Part.makePolygon(pts))


def _blank(params: PairParameters, j: int):
    """(body solid, ring solid) of revolution sharing the root-cone face."""
    fb = _planar_face(G.body_profile(params, j))
    fr = _planar_face(_ring_profile(params, j))
    _, pieces = fb.generalFuse([fr])
    comp = Part.Compound(pieces[0] + pieces[1])
    rev = comp.revolve(V(0, 0, 0), V(0, 0, 1), 360.0)
    body_probe = _body_probe(params, j)
    solids = rev.Solids
    body = [s for s in solids if s.isInside(body_probe, 1e-9, True)]
    ring = [s for s in solids if not s.isInside(body_probe, 1e-9, True)]
    if len(body) != 1 or len(ring) != 1:
        raise RuntimeError("wheel blank: expected one body and one ring solid")
    return body[0], ring[0]


def _body_probe(params, j):
    w = params.wheel(j)
    tm = 0.5 * (w.t_start + w.t_end)
    return _half_plane_point(G.profile_point(w, tm, params.depth * 1.001 + 1e-6))


def tooth_probe(params: PairParameters, j: int, k: int = 0):
    """A point inside tooth k of wheel j (the arc centre R_j1c at mid-range)."""
    w = params.wheel(j)
    tm = 0.5 * (w.t_start + w.t_end)
    q = G.aux_curve(w, tm, params.r, params.profile_angle, 1)
    return V(*(G.tooth_rotation(w, k) @ q))


def _sector_surface(params: PairParameters, j: int) -> Part.Face:
    """Helicoidal boundary S of the fundamental sector of wheel j: the ruled surface swept by
    the half-plane line through the middle of the tooth space before tooth 0 (azimuth of R_j1
    turned back by π/(2N)), perpendicular to the generatrix (along x), from above the top
    through the ring and the whole body.  Rot(k·2π/N)·S bounds the sector on the other side;
    the wheel is N rotated copies of that sector."""
    w = params.wheel(j)
    st, ct = math.sin(w.theta), math.cos(w.theta)
    gdir = np.array([st, -ct])
    inward = np.array([-ct, -st])
    top0 = G.profile_point(w, 0.0, 0.0)
    verts = np.vstack([G.body_profile(params, j), np.array(_ring_profile(params, j))])
    t_of = (verts - top0) @ gdir / w.n           # generatrix position of each vertex, in t
    x_of = (verts - top0) @ inward               # depth below the top line
    pad = 0.25 * params.depth
    span = float(t_of.max() - t_of.min())
    t_lo = float(t_of.min()) - 0.02 * span - pad / w.n
    t_hi = float(t_of.max()) + 0.02 * span + pad / w.n
    x_out = -0.5 * params.depth
    rho_stop = 0.5 * params.bore(j)
    x_deep = float(x_of.max()) + pad
    t = np.linspace(t_lo, t_hi, max(41, int(math.ceil((t_hi - t_lo) / 0.1)) + 1))
    tops = G.profile_point(w, t, 0.0)
    x_in = np.full_like(t, x_deep)
    if ct > 1e-9 and (tops[:, 0] - x_deep * ct).min() < rho_stop:
        # stop short of the axis: smooth minimum of x_deep and the depth where ρ = ρ_stop;
        # the smoothing (≤ log 2/β) stays below both the pad and the gap bore − ρ_stop
        x_axis = (tops[:, 0] - rho_stop) / ct
        gap = min(pad, (params.bore(j) - rho_stop) / ct) if params.bore(j) > 0 else pad
        beta = 4.0 * math.log(2.0) / gap
        lo = np.minimum(x_deep, x_axis)
        x_in = lo - np.log(np.exp(-beta * (x_deep - lo)) + np.exp(-beta * (x_axis - lo))) / beta
    turn = G.rot_z(-w.k * math.pi / (2 * w.N))
    radial = np.stack([w.k * np.cos(t), np.sin(t), 0.0 * t], axis=-1)    # azimuth of R_j1(t)
    edges = []
    for x in (np.full_like(t, x_out), x_in):
        rz = tops + x[:, None] * inward
        pts = (rz[:, :1] * radial + rz[:, 1:] * np.array([0.0, 0.0, 1.0])) @ turn.T
        c = Part.BSplineCurve()
        # S need not be accurate (it only has to stay in the spaces): a loose tolerance keeps
        # its pole count low; both edges use t as parameter, so the rulings lie in half-planes
        c.approximate(Points=_vectors(pts), Parameters=[float(v) for v in t], DegMax=6,
                      Tolerance=1e-4)
        edges.append(c.toShape())
    return Part.makeRuledSurface(edges[0], edges[1])


def _face_keys(shape):
    return {f.hashCode() for f in shape.Faces}


def _outer_faces(solids, exclude=()):
    """Faces bounding the union of ``solids`` (pieces of one general fuse, so common faces
    are the same face): faces of exactly one solid, not internal, not in ``exclude``."""
    count = Counter()
    faces = {}
    for s in solids:
        for f in s.Faces:
            if f.Orientation == "Internal":
                continue
            h = f.hashCode()
            count[h] += 1
            faces[h] = f
    return [faces[h] for h, c in count.items() if c == 1 and h not in exclude]


def _build_wheel_sector(params: PairParameters, j: int, seam=0.0) -> Part.Shape:
    """Wheel from one fundamental sector (body sector + tooth 0) and N − 1 rotated copies.

    One general fuse splits body and ring by the two flanks of tooth 0 and the sector
    boundaries S, Rot·S; the sector's faces minus those on S are rotated N times and sewn
    (copies meet on exactly rotated geometry).  No boolean per tooth."""
    w = params.wheel(j)
    body, ring = _blank(params, j)
    if seam:            # the blank is symmetric: turning it only moves its seam
        body, ring = _rotated(body, G.rot_z(seam)), _rotated(ring, G.rot_z(seam))
    f1, f2 = _cutting_flanks(params, j)
    s0 = _sector_surface(params, j)
    s1 = _rotated(s0, G.tooth_rotation(w, 1))
    result, pieces = body.generalFuse([ring, s0, s1, f1, f2])
    body_pieces, ring_pieces = pieces[0], pieces[1]
    on_s = {f.hashCode() for f in pieces[2] + pieces[3]}
    if len(body_pieces) != 2 or len(ring_pieces) != 4:
        raise RuntimeError(f"wheel {j}: sector split gave {len(body_pieces)} body and "
                           f"{len(ring_pieces)} ring pieces (expected 2 and 4)")
    # the tooth is the ring piece without a face on S; the body sector shares its root
    tooth = [r for r in ring_pieces if not (_face_keys(r) & on_s)]
    if len(tooth) != 1:
        raise RuntimeError(f"wheel {j}: tooth piece not found")
    tooth = tooth[0]
    sector = [b for b in body_pieces if _face_keys(b) & _face_keys(tooth)]
    if len(sector) != 1:
        raise RuntimeError(f"wheel {j}: body sector not found")
    faces = _outer_faces([sector[0], tooth], exclude=on_s)
    # copy the sector as one compound, so that its own edges stay shared in every copy and
    # the sewing only has to join the copies along S
    unit = Part.Compound(faces)
    if not unit.isValid():
        raise RuntimeError(f"wheel {j}: invalid sector")
    copies = []
    for k in range(w.N):
        c = unit.copy()
        if k:
            # copy=True: rotate the geometry itself (no TopLoc location on the copies): the
            # mesher then discretizes the sewn edges identically on both sides
            c.transformShape(matrix3(G.tooth_rotation(w, k)), True)
        copies.append(c)
    sewn = Part.Compound(copies)
    sewn.sewShape(SEW_TOLERANCE)
    shells = sewn.Shells
    if len(shells) != 1 or not shells[0].isClosed():
        raise RuntimeError(f"wheel {j}: sewing the sectors gave {len(shells)} shells")
    return Part.Solid(shells[0])


def _build_wheel_split(params: PairParameters, j: int, seam=0.0) -> Part.Shape:
    """Wheel by splitting the whole ring by all 2N flanks (slow; used for N = 1 and as the
    fallback)."""
    w = params.wheel(j)
    body, ring = _blank(params, j)
    if seam:
        body, ring = _rotated(body, G.rot_z(seam)), _rotated(ring, G.rot_z(seam))
    f1, f2 = _cutting_flanks(params, j)
    tools = [ring]
    for k in range(w.N):
        rot = G.tooth_rotation(w, k)
        tools.append(_rotated(f1, rot))
        tools.append(_rotated(f2, rot))
    result, pieces = body.generalFuse(tools)
    if len(pieces[0]) != 1 or len(pieces[1]) != 2 * w.N:
        raise RuntimeError(f"wheel {j}: the flanks split the tooth ring into "
                           f"{len(pieces[1])} pieces instead of {2 * w.N}")
    kept = list(pieces[0])
    for piece in pieces[1]:
        box = piece.BoundBox
        for k in range(w.N):
            q = tooth_probe(params, j, k)
            if box.isInside(q) and piece.isInside(q, 1e-9, True):
                kept.append(piece)
                break
    if len(kept) != w.N + 1:
        raise RuntimeError(f"wheel {j}: found {len(kept) - 1} teeth, expected {w.N}")
    return Part.Solid(Part.Shell(_outer_faces(kept)))


FULL_CHECK = False     # True: BRepCheck the whole wheel (the sector is always checked)


def _good(solid, full=True):
    return (solid is not None and not solid.isNull() and solid.ShapeType == "Solid"
            and len(solid.Shells) == 1 and solid.Shells[0].isClosed()
            and (not full or solid.isValid()))


def build_wheel(params: PairParameters, j: int) -> Part.Shape:
    """Wheel j (1 driving, 2 driven) as one closed solid in its own curve frame."""
    w = params.wheel(j)
    BUILD_COUNT[j] += 1
    solid = None
    if w.N >= 2:
        # OCC's general fuse occasionally misses an intersection of a long helicoidal face
        # with a seam of the revolved blank: then retry with the seam elsewhere
        for seam in (0.0, 0.37 * 2 * math.pi / w.N):
            try:
                solid = _without_dangling_edges(_build_wheel_sector(params, j, seam))
            except (RuntimeError, Part.OCCError):
                solid = None
            # the sector was checked; its rigid copies, sewn into one closed shell, need no
            # second full check (0.1–0.2 s) unless FULL_CHECK
            if _good(solid, full=FULL_CHECK):
                return solid
    error = None
    for seam in (0.0, 0.37 * 2 * math.pi / w.N):
        try:
            solid = _without_dangling_edges(_build_wheel_split(params, j, seam))
        except (RuntimeError, Part.OCCError) as e:
            solid, error = None, e
        if _good(solid):
            return solid
    raise RuntimeError(f"wheel {j}: could not build a valid solid ({error or 'invalid'})")


def _without_dangling_edges(solid):
    """Remove open wires.  Where a cutting flank's extension below the root leaves the body
    through an end face, the general fuse leaves its trace on that face as a one-edge open
    wire: harmless for the B-rep, but a mesher then skips the face."""
    dangling = [e for f in solid.Faces for w in f.Wires if not w.isClosed() for e in w.Edges]
    if not dangling:
        return solid
    cleaned = solid.removeShape(dangling)
    if cleaned.ShapeType != "Solid":
        cleaned = cleaned.Solids[0] if len(cleaned.Solids) == 1 else solid
    return cleaned


# ---------------------------------------------------------------------------------------------
# placement in the assembly (line-gear-math.md §4)
# ---------------------------------------------------------------------------------------------
def wheel_placement(params: PairParameters, j: int, phi: float) -> FreeCAD.Placement:
    """Placement of wheel j at driving rotation φ [rad]: driving turned by φ about +Z, driven
    by −φ/i about its axis u2 through O2."""
    pl = driving_placement(params, phi) if j == 1 else driven_placement(params, phi)
    return placement_of(pl)


def build_pair_shapes(params: PairParameters, phi: float = 0.0) -> Tuple[Part.Shape, Part.Shape]:
    """(driving, driven) solids placed in the assembly frame at meshing angle φ [rad]."""
    out = []
    for j in (1, 2):
        s = build_wheel(params, j)
        s.Placement = wheel_placement(params, j, phi)
        out.append(s)
    return tuple(out)
