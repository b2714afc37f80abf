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
  fixed assembly frame of docs/math.md §4.
- ``build_pair_shapes(params, phi=0)`` -> (driving, driven) solids placed in the assembly frame.

Construction of a wheel (all in its curve frame):

1. The blank W0 is the solid of revolution of the body profile (``core.geometry.body_profile``)
   plus the tooth ring: the band between the top cone Σ_j3 (through the contact curves) and the
   root cone (the top cone offset inwards by the depth), over the meshing range extended by the
   body margin along the generatrix.  The ring's ends are perpendicular to the generatrix
   (planes for θ = 0, cylinders for θ = 90°, cones in between): the teeth end flush there.
2. The two flanks of one tooth are swept slightly beyond the blank on every side (above the top,
   below the root, past both ends), so that they cut the ring transversally.
3. One tooth: a general fuse cuts tooth 0 out of the ring by its two flanks, with the seam of
   the revolved blank placed where it splits the tooth least (``_seam_azimuth``).  These are
   the build's only surface–surface intersections.
4. One space: the tooth-space face beside tooth 0 on the root surface, bounded by the root
   edges (flank ∩ root cone) of tooth 0 and of its neighbour (a rotated copy) and by arcs of
   the root circles; those circles of the body are split at the N teeth's root-edge ends.
5. The body faces but its root face and N copies of the tooth's faces without its root plus
   its space (geometry rotated, no locations) are sewn into one closed shell: no boolean per
   tooth.  If that fails: the whole ring split by all 2N flanks (slow).
6. One-edge open wires left on end faces by the flank extensions are removed (meshable).
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Dict, Optional, Tuple

import numpy as np

import FreeCAD
import Part

from ..core import geometry as G
from ..core.assembly import driven_placement, driving_placement
from ..core.params import PairParameters
from ..core.shaft import ring_profile
from .hub import finish_body

V = FreeCAD.Vector

CURVE_TOLERANCE = 1e-6          # mm, B-spline approximation of the analytic curves
CURVE_DEGREE = 8
CURVE_SAMPLES = 161             # analytic points fed to the approximation
CURVE_NAMES = ("R1", "R2", "R1c", "R2c")   # first/second contact curve, first/second aux curve
SEW_TOLERANCE = 1e-6           # mm, joining the rotated tooth copies to the body
BUILD_COUNT = Counter()         # wheel solids built per wheel index (tests: "only moved")
WHEEL_METHOD = {}               # j -> "teeth" (one tooth, copies sewn) or "split" (fallback)
FALLBACK_NOTE = {}              # j -> why the last build of wheel j left the design's flanks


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


def _tooth_copies(unit, w, count=None):
    """``unit`` and its copies turned by 1, 2, … tooth pitches (N in all, or ``count``).
    copy=True: the geometry itself is rotated (no TopLoc location on the copies): the mesher
    then discretizes the sewn edges identically on both sides."""
    copies = []
    for k in range(w.N if count is None else count):
        c = unit.copy()
        if k:
            c.transformShape(matrix3(G.tooth_rotation(w, k)), True)
        copies.append(c)
    return copies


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
    """(Δt before t_start, Δt after t_end, δ below the root, δ above the tip) of the cutting
    flanks: just enough to cross the ring ends, the root and the tip transversally."""
    w = params.wheel(j)
    r, phi = params.r, params.profile_angle
    hmax = r * (1.0 + math.sin(phi))
    d_below = params.depth + 0.5 * (hmax - params.depth)
    delta_root_ext, _ = G.flank_delta_range(r, phi, d_below)
    if hmax - params.depth < 1e-3 * r:
        delta_root_ext = math.pi / 2.0        # the arc already reaches its deepest point
    # above the tip the arc rises until δ = 3π/2 (then falls back into the tooth)
    delta_top_ext = params.tip_delta + 0.5 * (1.5 * math.pi - params.tip_delta)
    # a profile point sits r(cos φ + cos δ)·(±kv) off the spine, |cos φ + cos δ| ≤ 1 on the
    # flank, and |kv·g| = m'/v < 1: along the generatrix the profile reaches less than r ahead
    # of or behind the spine, on both flanks
    pad = 0.1 * params.depth + 1e-3
    dt_start = dt_end = (params.margin + r + pad) / w.n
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


def _cutting_flanks(params: PairParameters, j: int, kind: Optional[str] = None):
    """The two flanks of tooth 0 of wheel j, extended beyond its ring on every side.

    Driving wheel: the paper's sweeps Σ11, Σ12.  Driven wheel: its tooth 0 has its material on
    the +g side of R21 (docs/math.md §3 correction) — flank 1 along R21, flank 2 along
    Rot(−k2·φ2FR)·R21 — either the paper's sweeps (``driven_flanks = "swept"``: Σ22 and Σ21
    turned by −k2·φ2FR) or the flanks generated by the driving teeth (``"generated"``)."""
    if j == 2 and (kind or params.driven_flanks) == "generated":
        return [Part.Shell([generated_flank_face(params, which)]) for which in (1, 2)]
    w = params.wheel(j)
    dt0, dt1, d0, d1 = _flank_extension(params, j)
    out = []
    for which in ((1, 2) if j == 1 else (2, 1)):
        args = (params, j, which, w.t_start - dt0, w.t_end + dt1, d0, d1)
        try:
            shell = build_flank(*args)
            FLANK_METHOD[(j, which)] = "sweep"
        except Part.OCCError:
            shell = build_flank(*args, method="approximation")
            FLANK_METHOD[(j, which)] = "approximation"
        if j == 2:
            shell = _rotated(shell, G.driven_side_rotation(w))
        out.append(shell)
    return out


# half-planes along the tooth, heights across it (the ring).  24×11 left instant ratio errors
# of 0.27 % (120° example, reverse) from the B-spline's error between the nodes; 30×13 brings
# them to 0.04 % at the same build time (fewer cells need the conservative push).  OCC's
# mesher can fold a facet at No. 3's tooth ends with this grid: export.closed_mesh meshes again
GENERATED_GRID = (30, 13)


def generated_flank_grid(params: PairParameters, which: int, with_meta: bool = False):
    """Points (J, L, 3) of flank ``which`` of driven tooth 0 generated by the driving teeth
    (core.conjugate.swept_flank), in the driven curve frame, thinned by the backlash: computed
    over the ring (tip to root, the meshing range ± the margin) and extended linearly by one
    row on every side so that the face cuts the ring transversally."""
    from ..core import conjugate as CJ
    w = params.driven
    ext = 0.25 * params.r + 0.1 * params.depth
    thetas = np.linspace(*CJ.flank_azimuths(params, which, extra=0.0), GENERATED_GRID[0])
    heights = np.linspace(-params.depth, params.addendum, GENERATED_GRID[1])
    U, Phi = CJ.swept_flank(params, which, thetas, heights)
    # the flank leans along the tooth (u − n·t2 varies with the height), so at the ends of
    # the azimuth range part of it lies inside the ring: computed columns until every height
    # is past the ring's end faces (u = const)
    u_lo = w.n * w.t_start - params.margin
    u_hi = w.n * w.t_end + params.margin
    step = thetas[1] - thetas[0]
    for _ in range(40):
        lo_short = np.nanmax(U[0]) > u_lo
        hi_short = np.nanmin(U[-1]) < u_hi
        if not (lo_short or hi_short):
            break
        more = [thetas[0] - step] if lo_short else []
        more += [thetas[-1] + step] if hi_short else []
        V, P = CJ.swept_flank(params, which, np.array(more), heights)
        if lo_short:
            thetas, U = np.concatenate([[thetas[0] - step], thetas]), np.vstack([V[:1], U])
            Phi = np.vstack([P[:1], Phi])
        if hi_short:
            thetas, U = np.concatenate([thetas, [thetas[-1] + step]]), np.vstack([U, V[-1:]])
            Phi = np.vstack([Phi, P[-1:]])
    U, Phi = _across_creases(params, which, thetas, heights, U, Phi)
    U = _fill_rows(U, heights)
    n_th, n_h = len(thetas), len(heights)
    # rows outside on every side, by linear extension: across the tooth by the pad, along it
    # (the flank continued like its contact curve) by the pad beyond the ring's ends
    h0 = heights[0]
    heights, U = _extend(heights, U, ext, axis=1)
    l0 = int(np.argmin(np.abs(heights - h0)))
    t0_ = thetas[0]
    short = max(float(np.max(U[0] - (u_lo - ext))), float(np.max((u_hi + ext) - U[-1])), 0.0)
    thetas, U = _continue_helically(thetas, U, short / w.n + ext / w.n, w.n)
    j0 = int(np.argmin(np.abs(thetas - t0_)))
    computed = (j0, j0 + n_th, l0, l0 + n_h)
    meta = {"thetas": thetas, "heights": heights, "U": U, "computed": computed, "phi": Phi}
    pts = _grid_points(params, which, meta)
    return (pts, meta) if with_meta else pts


# rad: the generating instant jumps by more than this between two heights of a column where
# the swept boundary switches between two sheets (a crease; the instant changes by about
# 0.02 rad from one height to the next elsewhere)
CREASE_JUMP = 0.2


def _creases(Phi):
    """(j, l) of the cells (computed grid indices) whose generating instant jumps across
    the height step l → l + 1 by more than CREASE_JUMP: the swept boundary has a crease
    there, where one generating sheet takes over from another."""
    with np.errstate(invalid="ignore"):
        jump = np.abs(np.diff(Phi, axis=1)) > CREASE_JUMP
    return [(int(j), int(l)) for j, l in zip(*np.nonzero(jump))]


def _across_creases(params, which, thetas, heights, U, Phi):
    """The nodes either side of a crease, measured again with the other side's instant too:
    the scan of a node can miss the other sheet where it wins by a little (at the tooth ends
    of Table 1 No. 3 by 9–12 µm); the larger boundary is kept."""
    from ..core import conjugate as CJ
    pairs = _creases(Phi)
    if not pairs:
        return U, Phi
    nodes = sorted({(j, l) for j, l in pairs} | {(j, l + 1) for j, l in pairs})
    other = {}
    for j, l in pairs:
        other.setdefault((j, l), []).append(Phi[j, l + 1])
        other.setdefault((j, l + 1), []).append(Phi[j, l])
    width = 1 + max(len(v) for v in other.values())
    centres = np.full((len(nodes), width), np.nan)
    for k, (j, l) in enumerate(nodes):
        c = [Phi[j, l]] + other[(j, l)]
        centres[k, :len(c)] = c
    jj = np.array([j for j, _ in nodes])
    ll = np.array([l for _, l in nodes])
    Uq, inst = CJ.swept_near(params, which, thetas[jj], heights[ll], centres)
    sign = 1.0 if which == 1 else -1.0
    U, Phi = U.copy(), Phi.copy()
    better = np.isfinite(Uq) & (~np.isfinite(U[jj, ll]) | (sign * (Uq - U[jj, ll]) > 0))
    U[jj[better], ll[better]] = Uq[better]
    Phi[jj[better], ll[better]] = inst[better]
    return U, Phi


def _grid_points(params, which, meta):
    from ..core import conjugate as CJ
    pts = CJ.halfplane_point(params.driven, meta["thetas"][:, None], meta["U"],
                             meta["heights"][None, :])
    return pts @ CJ.driven_flank_turn(params, which).T


def _node_parameters(surf, grid):
    """(u of every grid row, v of every grid column) of an interpolating surface: the surface
    passes through every node and a tensor-product interpolation gives all nodes of a row one
    u (of a column one v), so projecting one node per row and per column finds them."""
    J, L = grid.shape[:2]
    # OCC's interpolation puts a knot at every node's parameter (measured: equal to 1e-14 on
    # the examples' flanks); projecting a node costs about 1 ms, so the knots serve when there
    # is one per node
    ku, kv = surf.getUKnots(), surf.getVKnots()
    if len(ku) == J and len(kv) == L:
        return np.array(ku, float), np.array(kv, float)
    us = [surf.parameter(V(*grid[j, L // 2]))[0] for j in range(J)]
    vs = [surf.parameter(V(*grid[J // 2, l]))[1] for l in range(L)]
    return np.array(us), np.array(vs)


def _conservative(params, which, surf, meta, cells=None, nodes=None):
    """Check the interpolating surface against the swept boundary at check points of the
    computed grid cells, by the kind of each (``cells``: cell → kind, cells absent skipped):
    "middle" its middle, "fine" nine points, "crease" 16 points; along the tip edge also its
    quarters.  The first time (``cells`` None) every cell is checked, the cells at and beside
    a crease as "crease".  A check point is the surface point at the cell's parameters; the
    swept boundary is computed at its own (θ, h).  Returns (U offsets along the generatrix, into the tooth, at the corners of every cell where the
    surface stands in the swept space by more than GENERATED_CHECK — None if none does —, the
    set of those cells)."""
    from ..core import conjugate as CJ
    w = params.driven
    j0, j1, l0, l1 = meta["computed"]
    us, vs = nodes if nodes is not None else _node_parameters(surf, _grid_points(params, which,
                                                                                 meta))
    pts = []                                  # (cell j, cell l, fraction along θ, along h)
    tip = l1 - 2                              # the cells along the tooth's tip edge
    # the cells at a crease of the boundary and beside it: the interpolant overshoots the
    # crease between the check points of a cell's middle (Table 1 No. 3, flank 1 at θ = 0.025:
    # 0.6 µm into the swept space at a quarter cell beside the crease, the forward rest at
    # φ = 0.65 came 17 µrad early on it)
    if cells is None:
        crease = {(j + j0, l + l0 + dl) for j, l in _creases(meta["phi"]) for dl in (-1, 0, 1)}
        cells = {(j, l): "crease" if (j, l) in crease else "middle"
                 for j in range(j0, j1 - 1) for l in range(l0, l1 - 1)}
    quarters = (0.25, 0.5, 0.75)
    fractions = {"crease": (0.125, 0.375, 0.625, 0.875), "fine": quarters, "middle": (0.5,)}
    for j in range(j0, j1 - 1):
        for l in range(l0, l1 - 1):
            kind = cells.get((j, l))
            if kind is None:
                continue
            pts += [(j, l, a, b) for a in fractions[kind] for b in fractions[kind]]
            if l == tip:
                # the tip edge itself (the top node row): a driving flank that slides much
                # meets the driven tooth there (120° example, φ = 2.09, reverse: 0.63 µm into
                # the swept space between two nodes, 39 µrad early)
                pts += [(j, l, a, 1.0) for a in quarters]
    if not pts:
        return None, set()
    cj, cl, fa, fb = (np.array(x) for x in zip(*pts))
    back = CJ.driven_flank_turn(params, which).T
    feet = np.array([_vec3(surf.value(float(us[j] + a * (us[j + 1] - us[j])),
                                      float(vs[l] + b * (vs[l + 1] - vs[l]))))
                     for j, l, a, b in zip(cj, cl, fa, fb)]) @ back.T
    tf = np.arctan2(feet[:, 1], feet[:, 0])
    uf, hf = CJ.halfplane_coords(w, feet)
    # the boundary's instants at the cell's corners are where to look (the boundary may switch
    # between sheets inside a cell: each corner's instant is tried)
    P = meta["phi"]
    pj, pl = cj - j0, cl - l0
    centres = np.stack([P[pj, pl], P[pj + 1, pl], P[pj, pl + 1], P[pj + 1, pl + 1]], axis=-1)
    Uq, _ = CJ.swept_near(params, which, tf, hf, centres)
    sign = 1.0 if which == 1 else -1.0          # the tooth lies at larger u for flank 1
    inside = sign * (Uq - uf)
    push = np.zeros_like(meta["U"])
    bad = set()
    for k in np.nonzero(np.isfinite(inside) & (inside > GENERATED_CHECK))[0]:
        bad.add((int(cj[k]), int(cl[k])))
        d = sign * (inside[k] + GENERATED_CHECK)
        for ja in (cj[k], cj[k] + 1):
            for lb in (cl[k], cl[k] + 1):
                if abs(d) > abs(push[ja, lb]):
                    push[ja, lb] = d
    return (push if bad else None), bad


def _vec3(v):
    return np.array([v.x, v.y, v.z], dtype=float)


def _extend(x, U, pad, axis):
    """x extended by at least ``pad`` at both ends in steps of its own spacing (an even
    spacing keeps the interpolating surface from overshooting), U by linear extrapolation
    along ``axis``."""
    U = np.moveaxis(U, axis, 0)
    dx0, dx1 = x[1] - x[0], x[-1] - x[-2]
    n0, n1 = int(math.ceil(pad / dx0)), int(math.ceil(pad / dx1))
    k0, k1 = np.arange(n0, 0, -1), np.arange(1, n1 + 1)
    lo = U[0][None] - (U[1] - U[0])[None] * k0.reshape((-1,) + (1,) * (U.ndim - 1))
    hi = U[-1][None] + (U[-1] - U[-2])[None] * k1.reshape((-1,) + (1,) * (U.ndim - 1))
    x = np.concatenate([x[0] - dx0 * k0, x, x[-1] + dx1 * k1])
    U = np.concatenate([lo, U, hi], axis=0)
    return x, np.moveaxis(U, 0, axis)


def _continue_helically(thetas, U, pad, n):
    """Rows added beyond both ends of the θ range (at least ``pad``, in steps of the grid's
    spacing), each the end row moved along the generatrix by n·Δθ: the flank continued
    like its contact curve (u = n·t2 along R2w), whatever the end row's own slope."""
    d0, d1 = thetas[1] - thetas[0], thetas[-1] - thetas[-2]
    k0 = np.arange(int(math.ceil(pad / d0)), 0, -1)
    k1 = np.arange(1, int(math.ceil(pad / d1)) + 1)
    lo = U[0][None, :] - n * d0 * k0[:, None]
    hi = U[-1][None, :] + n * d1 * k1[:, None]
    return (np.concatenate([thetas[0] - d0 * k0, thetas, thetas[-1] + d1 * k1]),
            np.concatenate([lo, U, hi], axis=0))


def _fill_rows(U, x):
    """Fill NaN ends of each row of U by linear extrapolation from its valid points."""
    out = U.copy()
    for r in range(U.shape[0]):
        good = np.isfinite(U[r])
        if good.all():
            continue
        if good.sum() < 2:
            raise RuntimeError("generated flank: the driving teeth do not reach the driven "
                               "tooth along its length")
        xs, ys = x[good], U[r][good]
        lo = np.polyfit(xs[:2], ys[:2], 1)
        hi = np.polyfit(xs[-2:], ys[-2:], 1)
        out[r] = np.where(good, U[r], np.where(x < xs[0], np.polyval(lo, x), np.polyval(hi, x)))
    return out


GENERATED_CHECK = 1e-4        # mm: the face may stand this far into the swept space


def generated_flank_face(params: PairParameters, which: int) -> Part.Face:
    """B-spline face through the generated flank grid (``generated_flank_grid``), checked at
    the middle of every grid cell against the swept boundary and pushed into the tooth where
    it stood in the swept space (``_conservative``)."""
    grid, meta = generated_flank_grid(params, which, with_meta=True)
    surf = Part.BSplineSurface()
    # interpolation (cubic, through every grid point): the swept boundary may have creases
    # where it switches between two generating sheets, which a smoothing approximation
    # rounds off by several µm; an interpolation overshoots them by about as much, which the
    # check takes back
    surf.interpolate([_vectors(row) for row in grid])
    # the first check at every cell's middle (more points at creases and the tip edge), the
    # next ones at nine points of the cells that stood in the swept space and the middles of
    # their neighbours; the surface's parameters of the nodes
    # barely move with a push, and any surface point is a valid check point, so the first
    # surface's serve throughout
    cells, nodes = None, _node_parameters(surf, grid)
    for _ in range(3):
        push, bad = _conservative(params, which, surf, meta, cells, nodes)
        if push is None:
            break
        # a push moves the corners of the cells that stood in the swept space, and with them
        # their neighbours a little: nine points of the first, the middle of the others
        cells = {(j + dj, l + dl): "middle" for j, l in bad for dj in (-1, 0, 1)
                 for dl in (-1, 0, 1)}
        cells.update({c: "fine" for c in bad})
        meta["U"] = meta["U"] + push
        grid = _grid_points(params, which, meta)
        surf = Part.BSplineSurface()
        surf.interpolate([_vectors(row) for row in grid])
    FLANK_METHOD[(2, which)] = "generated"
    return Part.Face(surf)


# ---------------------------------------------------------------------------------------------
# body and ring
# ---------------------------------------------------------------------------------------------
def _ring_profile(params: PairParameters, j: int):
    """(ρ, z) quad of the tooth ring: tip cone (an addendum above the pitch cone) to root cone
    (a dedendum below it), meshing range ± margin (``core.shaft.ring_profile``)."""
    return list(ring_profile(params, j))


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
    """A point inside tooth k of wheel j: on the middle of the tooth between its two contact
    curves at mid-range, halfway between tip and root."""
    w = params.wheel(j)
    tm = 0.5 * (w.t_start + w.t_end)
    q = G.contact_curve(w, tm, 1) + 0.5 * (params.depth - params.addendum) * G.frame(w, tm).x
    half = 0.5 * w.k * w.phiFR * (1.0 if j == 1 else -1.0)
    return V(*(G.tooth_rotation(w, k) @ G.rot_z(half) @ q))


def _root_test(params: PairParameters, j: int):
    """Predicate ``on_root(q, tol)``: does a point lie on the body's root face, the part of the
    root cone (cylinder, plane) shared by body and tooth ring?  (Near an axis the ring can
    reach beyond the body: the teeth then overhang the bore.)  Analytic in the axial
    half-plane, so it holds for any turn of the blank about the axis."""
    prof = _ring_profile(params, j)
    c, d = np.asarray(prof[2], dtype=float), np.asarray(prof[3], dtype=float)
    length = float(np.linalg.norm(d - c))
    g = (d - c) / length
    body = G.body_profile(params, j) - c
    off = np.abs(body[:, 0] * g[1] - body[:, 1] * g[0])
    along = (body @ g)[off <= 1e-9 * max(1.0, length)]
    lo, hi = max(0.0, float(along.min())), min(length, float(along.max()))

    def on_root(q, tol=1e-7):
        rho, z = math.hypot(q.x, q.y) - c[0], q.z - c[1]
        a = rho * g[0] + z * g[1]
        return abs(rho * g[1] - z * g[0]) <= tol and lo - tol <= a <= hi + tol
    return on_root


def _face_on(face, on_surface):
    """Does ``face`` lie on a surface of revolution of the blank?  Its faces are revolved
    polygon sides, so a face lies on one exactly when all its edges do (each within its own
    tolerance: intersection edges and their vertices sit up to that far off the surfaces)."""
    circles = set()
    for e in face.Edges:
        a, b = e.ParameterRange
        tol = 2.0 * max([e.Tolerance] + [v.Tolerance for v in e.Vertexes])
        for q in (e.valueAt(a + s * (b - a)) for s in (0.0, 0.5, 1.0)):
            if not on_surface(q, tol):
                return False
            step = max(tol, 1e-9)
            circles.add((round(math.hypot(q.x, q.y) / step), round(q.z / step)))
    # a face whose edges all lie on one circle (a disc closing the body at the root's end
    # circle, e.g. over a blind bore) only touches the surface there
    return len(circles) > 1


def _closed_loops(edges):
    """The closed loops among ``edges`` (end points matched within their vertices'
    tolerance), each as a list of edges in order; chains that do not close are left out."""
    ends = [(e.Vertexes[0].Point, e.Vertexes[-1].Point) for e in edges]
    tol = 4.0 * max(v.Tolerance for e in edges for v in e.Vertexes)
    unused = set(range(len(edges)))
    loops = []
    while unused:
        i = min(unused)
        unused.discard(i)
        start, cur = ends[i]
        loop = [edges[i]]
        while cur.distanceToPoint(start) > tol:
            for k in unused:
                a, b = ends[k]
                if a.distanceToPoint(cur) <= tol or b.distanceToPoint(cur) <= tol:
                    cur = b if a.distanceToPoint(cur) <= tol else a
                    break
            else:
                loop = None
                break
            unused.discard(k)
            loop.append(edges[k])
        if loop:
            loops.append(loop)
    return loops


def _azimuth(q):
    return math.atan2(q.y, q.x)


def _arc_span(e):
    """(ρ, z, start azimuth, angular length) of a circle arc about the wheel axis."""
    a, b = e.ParameterRange
    p0, pm, p1 = e.valueAt(a), e.valueAt(0.5 * (a + b)), e.valueAt(b)
    a0 = _azimuth(p0)
    to_mid, to_end = (_azimuth(pm) - a0) % (2 * math.pi), (_azimuth(p1) - a0) % (2 * math.pi)
    if to_end < 1e-12:                      # a whole circle
        to_end = 2 * math.pi
    if to_mid <= to_end:                    # counter-clockwise from p0 through pm to p1
        return math.hypot(p0.x, p0.y), p0.z, a0, to_end
    return math.hypot(p0.x, p0.y), p0.z, _azimuth(p1), (a0 - _azimuth(p1)) % (2 * math.pi)


def _split_root_circles(params: PairParameters, j: int, body, root_edges):
    """(body faces but its root face, root face): the root face's boundary circles split at
    the end points of the N teeth's root edges (vertices on edges: no intersection of curves
    or surfaces), so that they meet the teeth's and the spaces' arcs edge to edge."""
    w = params.wheel(j)
    edges = [e for c in _tooth_copies(Part.Compound(root_edges), w) for e in c.Edges]
    ends = list({v.hashCode(): v for e in edges for v in e.Vertexes}.values())
    _, pieces = body.generalFuse(ends)
    if len(pieces[0]) != 1:
        raise RuntimeError(f"wheel {j}: splitting the root circles split the body")
    on_root = _root_test(params, j)
    faces = pieces[0][0].Faces
    root = [f for f in faces if _face_on(f, on_root)]
    if len(root) != 1:
        raise RuntimeError(f"wheel {j}: {len(root)} root faces on the body, expected 1")
    return [f for f in faces if not f.isSame(root[0])], root[0]


def _space_face(params: PairParameters, j: int, root, root_edges, root_arcs):
    """The tooth-space face beside tooth 0 on the root surface: bounded by the root edges
    (flank ∩ root cone) of tooth 0 and of its neighbour and by the arcs of the root face's
    circles between them (the arcs not under a tooth: tooth 0's are ``root_arcs``)."""
    w = params.wheel(j)
    pitch = 2 * math.pi / w.N
    feet = [_arc_span(e) for e in root_arcs]

    def under_a_tooth(e):
        rho, z, a0, length = _arc_span(e)
        mid = a0 + 0.5 * length
        return any(abs(rho - r) <= 1e-6 * max(1.0, r) and abs(z - zz) <= 1e-6 * max(1.0, r)
                   and (mid - s) % pitch <= span for r, zz, s, span in feet)
    teeth = _tooth_copies(Part.Compound(root_edges), w, count=min(2, w.N))
    edges = [e for c in teeth for e in c.Edges]
    corners = [v.Point for e in edges for v in e.Vertexes]
    tol = 4.0 * max(v.Tolerance for e in edges for v in e.Vertexes)
    arcs = [e for e in root.Edges if isinstance(e.Curve, Part.Circle) and not under_a_tooth(e)
            and any(v.Point.distanceToPoint(c) <= tol for v in e.Vertexes for c in corners)]
    loops = _closed_loops(arcs + edges)
    if not loops:
        raise RuntimeError(f"wheel {j}: the tooth space beside tooth 0 does not close")
    face = Part.Face(root.Surface, Part.Wire(loops[0]))
    face.validate()                 # p-curves of the edges on the root surface
    if not face.isValid() or face.Area <= 0:
        raise RuntimeError(f"wheel {j}: invalid tooth-space face")
    return face


def tooth_azimuth_span(params: PairParameters, j: int, flanks=None) -> Tuple[float, float]:
    """(lo, hi): the azimuth interval [rad] covered by tooth 0 of wheel j (its cutting flanks
    where they lie in the ring: between tip and root, within the ring ends), unwrapped:
    hi − lo > 2π for a tooth winding more than a turn."""
    from ..core.conjugate import halfplane_coords
    w = params.wheel(j)
    flanks = flanks if flanks is not None else _cutting_flanks(params, j)
    u_lo = w.n * w.t_start - params.margin
    u_hi = w.n * w.t_end + params.margin
    curves = []
    for shell in flanks:
        for f in shell.Faces:
            u0, u1, v0, v1 = f.ParameterRange
            along_u = f.Surface.NbUPoles >= f.Surface.NbVPoles
            for a in np.linspace(0.0, 1.0, 9):
                ss = np.linspace(0.0, 1.0, 240)
                uv = [(u0 + (u1 - u0) * x, v0 + (v1 - v0) * a) if along_u else
                      (u0 + (u1 - u0) * a, v0 + (v1 - v0) * x) for x in ss]
                pts = np.array([[q.x, q.y, q.z] for q in (f.valueAt(*c) for c in uv)])
                g, h = halfplane_coords(w, pts)
                inside = (h <= params.addendum) & (h >= -params.depth) & (g >= u_lo) & (g <= u_hi)
                if inside.sum() >= 2:
                    curves.append(np.unwrap(np.arctan2(pts[inside, 1], pts[inside, 0])))
    curves = [a - 2 * math.pi * round((a[0] - curves[0][0]) / (2 * math.pi)) for a in curves]
    return float(min(a.min() for a in curves)), float(max(a.max() for a in curves))


def _seam_azimuth(lo: float, hi: float) -> float:
    """Azimuth for the seam of the revolved blank: where it splits tooth 0 least.

    The seam of the ring's faces of revolution splits every face of the tooth it crosses (the
    copies inherit the split), and a crossing near a tooth end leaves sliver faces.  A tooth
    within a turn: the seam goes into the middle of the gap and crosses nothing; a tooth of up
    to two turns is crossed once, at its middle, where every azimuth is covered only once.
    [lo, hi]: ``tooth_azimuth_span``."""
    middle = 0.5 * (lo + hi)
    return middle + math.pi if hi - lo < 2 * math.pi - 0.1 else middle


def _flank_pieces(face, n):
    """``face`` (a swept flank) as n faces on its surface, cut at iso-lines along the spine
    (the surface's longer direction).  OCC's intersection of one long helicoidal face with a
    periodic face can miss part of the curve; shorter pieces intersect reliably."""
    if n <= 1:
        return [face]
    s = face.Surface
    u0, u1, v0, v1 = face.ParameterRange
    if s.NbVPoles >= s.NbUPoles:
        return [s.toShape(u0, u1, v0 + (v1 - v0) * k / n, v0 + (v1 - v0) * (k + 1) / n)
                for k in range(n)]
    return [s.toShape(u0 + (u1 - u0) * k / n, u0 + (u1 - u0) * (k + 1) / n, v0, v1)
            for k in range(n)]


def _build_wheel_teeth(params: PairParameters, j: int, seam=0.0,
                       flank_pieces=1, flanks=None) -> Part.Shape:
    """Wheel from one tooth, one tooth space and the body.

    One general fuse cuts tooth 0 out of the ring by its two flanks (the only surface–surface
    intersections of the build); the space beside it is made on the root surface from the
    root edges of tooth 0 and its neighbour (``_space_face``); the body's faces but its root
    face and N rotated copies of the tooth (all its faces but its root) with its space are
    sewn into one closed shell.  No boolean per tooth."""
    w = params.wheel(j)
    body, ring = _blank(params, j)
    if seam:            # the blank is symmetric: turning it only moves its seam
        body, ring = _rotated(body, G.rot_z(seam)), _rotated(ring, G.rot_z(seam))
    body = finish_body(params, j, body)       # the bore's D-flat, keyway, set screw (at +x)
    flanks = flanks if flanks is not None else _cutting_flanks(params, j)
    flank_faces = [q for shell in flanks for f in shell.Faces
                   for q in _flank_pieces(f, flank_pieces)]
    _, pieces = ring.generalFuse(flank_faces)
    probe = tooth_probe(params, j, 0)
    tooth = [s for s in pieces[0]
             if s.BoundBox.isInside(probe) and s.isInside(probe, 1e-9, True)]
    if len(tooth) != 1:
        raise RuntimeError(f"wheel {j}: the flanks did not cut one tooth out of the ring")
    tooth = tooth[0]
    if not tooth.isValid():
        raise RuntimeError(f"wheel {j}: invalid tooth")
    on_root = _root_test(params, j)
    root = [f for f in tooth.Faces if _face_on(f, on_root)]
    root_keys = {f.hashCode() for f in root}
    flank_edges = {e.hashCode() for images in pieces[1:] for f in images for e in f.Edges}
    root_edges = list({e.hashCode(): e for f in root for e in f.Edges
                       if e.hashCode() in flank_edges}.values())
    root_arcs = [e for f in root for e in f.Edges
                 if e.hashCode() not in flank_edges and isinstance(e.Curve, Part.Circle)]
    if not root or not root_edges or not root_arcs:
        raise RuntimeError(f"wheel {j}: tooth root not found")
    kept, body_root = _split_root_circles(params, j, body, root_edges)
    space = _space_face(params, j, body_root, root_edges, root_arcs)
    # copy the tooth and its space as one compound, so that its own edges stay shared in every
    # copy and the sewing only has to join the copies to each other and to the body
    unit = Part.Compound([f for f in tooth.Faces if f.hashCode() not in root_keys] + [space])
    copies = _tooth_copies(unit, w)
    sewn = Part.Compound(kept + copies)
    sewn.sewShape(SEW_TOLERANCE)
    shells = sewn.Shells
    if len(shells) != 1 or not shells[0].isClosed():
        raise RuntimeError(f"wheel {j}: sewing the teeth to the body gave {len(shells)} shells")
    if len(shells[0].Faces) != len(kept) + w.N * len(unit.Faces):
        raise RuntimeError(f"wheel {j}: sewing lost faces")
    return Part.Solid(shells[0])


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


def _build_wheel_split(params: PairParameters, j: int, seam=0.0, flanks=None) -> Part.Shape:
    """Wheel by splitting the whole ring by all 2N flanks (slow; used for N = 1 and as the
    fallback)."""
    w = params.wheel(j)
    body, ring = _blank(params, j)
    if seam:
        body, ring = _rotated(body, G.rot_z(seam)), _rotated(ring, G.rot_z(seam))
    body = finish_body(params, j, body)
    f1, f2 = flanks if flanks is not None else _cutting_flanks(params, j)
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


FULL_CHECK = False     # True: BRepCheck the whole wheel (tooth and space are always checked)


def _good(solid, full=True):
    return (solid is not None and not solid.isNull() and solid.ShapeType == "Solid"
            and len(solid.Shells) == 1 and solid.Shells[0].isClosed()
            and (not full or solid.isValid()))


def flanks_built(params: PairParameters, j: int) -> str:
    """What the last build of wheel j made its flanks of, in a line: "swept" (the paper's arc
    sweeps), "generated" (driven, by the driving teeth), or "swept, not generated: <why>"
    (the driven fallback, FALLBACK_NOTE)."""
    if j == 2 and j in FALLBACK_NOTE:
        return f"swept, not generated: {FALLBACK_NOTE[j]}"
    return "generated" if j == 2 and params.driven_flanks == "generated" else "swept"


def build_wheel(params: PairParameters, j: int) -> Part.Shape:
    """Wheel j (1 driving, 2 driven) as one closed solid in its own curve frame."""
    w = params.wheel(j)
    BUILD_COUNT[j] += 1
    solid = None
    WHEEL_METHOD[j] = "teeth"
    # OCC's general fuse occasionally misses part of the intersection of a long helicoidal
    # flank with a face of revolution: then retry with the seam elsewhere and with each flank
    # cut into pieces along its length (about one per half turn of the tooth)
    flanks = _cutting_flanks(params, j)
    FALLBACK_NOTE.pop(j, None)
    if j == 2 and params.driven_flanks == "generated" and _folded(flanks):
        # near a cone apex the swept boundary can fold over itself (Table 1 No. 2 with
        # t_start ≤ −2): no valid solid has that face, and the general fuse of a folded face
        # takes minutes to fail (measured 67–400 s); the check costs 0.04 s on No. 2.  The
        # paper's swept flanks are built instead, and said so
        flanks = _cutting_flanks(params, j, "swept")
        solid, error = _teeth_attempts(params, j, flanks)
        if solid is not None:
            WHEEL_METHOD[j] = "teeth, swept flanks"
            FALLBACK_NOTE[j] = (
                "the generated driven flanks fold over themselves (self-intersecting faces: "
                "the swept boundary near the cone apex); the driven wheel was built with the "
                "paper's swept flanks instead (driven_flanks = \"swept\"): run the drive check "
                "for its interference, or move t_start away from the apex")
            FreeCAD.Console.PrintWarning(f"LineGear: driven wheel: {FALLBACK_NOTE[j]}\n")
            return solid
    else:
        solid, error = _teeth_attempts(params, j, flanks)
        if solid is not None:
            return solid
    if w.N == 1:        # the split path would repeat the same cut of the one tooth
        raise RuntimeError(f"wheel {j}: could not build a valid solid ({error or 'invalid'})")
    WHEEL_METHOD[j] = "split"
    for seam in (0.0, 0.37 * 2 * math.pi / w.N):
        try:
            solid = _without_dangling_edges(_build_wheel_split(params, j, seam, flanks))
        except (RuntimeError, Part.OCCError) as e:
            solid, error = None, e
        if _good(solid):
            return solid
    raise RuntimeError(f"wheel {j}: could not build a valid solid ({error or 'invalid'})")


def _teeth_attempts(params: PairParameters, j: int, flanks):
    """(solid, None) from the first of the tooth-copy builds that gives a good solid, or
    (None, the last error)."""
    w = params.wheel(j)
    lo, hi = tooth_azimuth_span(params, j, flanks)
    base = _seam_azimuth(lo, hi)
    pieces = max(2, math.ceil((hi - lo) / math.pi))
    other = base + 0.37 * 2 * math.pi / w.N
    attempts = [(base, 1), (other, 1), (base, pieces), (other, pieces + 1)]
    if hi - lo > 4 * math.pi:       # a tooth of two turns or more: whole flanks rarely cut
        attempts = attempts[2:] + attempts[:2]
    error = None
    for seam, n in attempts:
        try:
            solid = _without_dangling_edges(_build_wheel_teeth(params, j, seam, n, flanks))
        except (RuntimeError, Part.OCCError) as e:
            solid, error = None, e
        # the tooth and its space were checked; their rigid copies, sewn into one closed
        # shell that kept every face, need no second full check (0.1–0.2 s) unless FULL_CHECK
        if _good(solid, full=FULL_CHECK):
            return solid, None
    return None, error


def _folded(flanks) -> bool:
    """Does a face of the cutting flanks intersect itself (OCC's BOP check)?"""
    for shell in flanks:
        try:
            shell.check(True)
        except (ValueError, RuntimeError, Part.OCCError) as e:
            if "SelfIntersect" in str(e):
                return True
    return False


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
# placement in the assembly (docs/math.md §4)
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
