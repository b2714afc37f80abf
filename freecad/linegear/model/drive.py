"""Drive simulation: does the built pair run?  Measured on the B-rep solids.

The driving wheel is set to φ_k over one meshing cycle (K steps of 2π/N1 / K, K + 1 positions,
the last one repeating the first one a driving tooth further on).  At each position the driven
wheel is turned about its axis from its nominal angle ψ_nom = −φ/i until it rests on its
flanks:

* forward (the driving wheel turns +φ and pushes with its flanks Σ11 on the driven flanks along
  R21): the driven wheel lags as far as it can, ψ_fwd = ψ_nom + δ_max;
* reverse (pushing with Σ12 on the flanks along R22): ψ_rev = ψ_nom + δ_min;

where [δ_min, δ_max] is the range of extra driven rotations δ (about +u2) for which the solids
do not overlap.  backlash = δ_max − δ_min (≤ 0: the wheels jam); transmission error
TE = ψ − ψ_nom; instant ratio between positions i_k = −Δφ/Δψ, forward and reverse.

How the range is measured (search on samples, confirm on the B-rep):

1. every face of both solids is tessellated once (points on the faces, in each wheel's frame);
2. at each position the driven points are placed in the driving wheel's frame, the nearest
   driving sample (k-d tree) gives a first signed distance; the driven points within a band of
   the driving surface are projected exactly onto the driving B-rep face of that sample
   (``Surface.parameter`` / ``value`` / ``normalAt``): exact signed distance sd (> 0 outside
   the driving solid) and its rate under a driven turn, ∂sd/∂δ = n·(u2 × (q − O2));
3. each such point bounds δ: a point with ∂sd/∂δ < 0 (a forward-carrying flank) reaches the
   driving surface at δ = −sd/(∂sd/∂δ) > … from above, one with ∂sd/∂δ > 0 from below;
   δ_max, δ_min are the tightest bounds;
4. around the limiting sample, and around the next most limiting samples elsewhere along the
   contact (the touch angle has a long narrow valley along the contact line, whose floor the
   samples can miss), the touch angle is minimised continuously over the driven face (its
   (u, v)); a minimum counts where its point touches the driving solid itself (not only the
   surface of the face it was measured on); the driven wheel is turned there and the exact
   signed distances are checked again (the rest is accepted when no point then lies deeper
   than ``TOUCH_TOL`` in the driving solid).  A rest far from where the touch angles were
   linearised (a backlash) is found by measuring the samples again at the sampled rest
   first (``RELINEARISE``).

Interference at the nominal place: ∫ max(0, −sd) dA over the driven surface near the driving
one (samples with exact signed distances; OCC's boolean common of solids whose flanks touch
along a line does not finish).  The B-rep drive test: the driven wheel turned by ± a quarter
of its pitch, the boolean common of the placed solids must be non-zero both ways (teeth that
push each other collide there).  Contact: the driven points that touch at the rest position (|sd| ≤ TOUCH_TOL)
and their distance from the analytic meshing points of that flank pair.
"""
from __future__ import annotations

import math
import time
from typing import Any, Callable, Dict, List, Optional

import numpy as np

import FreeCAD
import Part

from ..core import assembly as asm
from ..core import sliding as sl
from ..core.params import DEG, DesignError, PairParameters

TOUCH_TOL = 1e-4          # mm: a driven point this close to the driving surface touches it
TESSELLATION = 0.01       # mm: chordal tolerance of the sample points (search only)
VOLUME_TOL = 1e-9
CONTACT_TOL = 1e-3        # mm: points within this of the closest one make up the contact
# mm: a projected distance below −DEEP is checked against the other nearby faces and by the
# classifier.  A projection onto the face of the nearest sample can be inside by a few µm while
# the point lies outside the solid (Table 1 No. 2 with backlash 0.05 mm, φ = 2.62: a driven
# tooth corner projected onto the driving tip cone at −9.4 µm, 4.6 µm outside by the
# classifier and distToShape; the rest was taken there, 0.15 mrad early).  A rest admits
# TOUCH_TOL, so anything deeper than twice that is checked
DEEP = 2 * TOUCH_TOL
MAX_REFINE = 2e-3         # rad: largest correction of a sampled rest angle
# a driven point whose distance to the driving solid changes by less than this fraction of the
# flank's normal lever (mm/rad, at mid-range) per turn of the driven wheel does not carry: its contact normal points nearly
# at the driven axis.  Flank contacts have rates of about the lever (0.5–2 ×); the corners of
# the tooth ends against the mate's end cone or root (60° example at φ = 2.356: 8 µm deep,
# 0.41 mm/rad against a lever of 7 mm/rad; Table 1 No. 1: 4 µm, 0.49 mm/rad) are interference a
# turn cannot clear: counted in the interference, never taken for a rest
CARRY_RATE = 0.2
REFINE_BAND = 0.03        # mm: samples closer than this (coarse estimate) are refined exactly
RESTARTS = 2              # rests measured again where nothing carrying touches at the first
# mm: a rest whose turn from where its touch angles were linearised moves the driven points by
# more than this (at the mid-range lever) is measured again from there (the second order of a
# distance over a turn of 2 µm on flanks of curvature 1/mm: 2 nm), at most RELINEARISE_STEPS
# times
RELINEARISE = 2e-3
RELINEARISE_STEPS = 3
# the touch angle refined continuously from up to SEEDS samples (the limiting one and the next
# most limiting ones within SEED_WINDOW rad of it, SEED_SPACING mm apart): a sample off the
# floor of the touch angle's valley, s across it, bounds late by about κ·s²/(2·lever), up to
# 0.2 mrad with samples 0.1 mm apart on flanks of relative curvature 1/mm
SEEDS = 5
SEED_WINDOW = 3e-4
SEED_SPACING = 0.05


def _model():
    from .. import model
    return model


def _vec(p) -> np.ndarray:
    return np.array([p.x, p.y, p.z], dtype=float)


def _fv(p) -> "FreeCAD.Vector":
    return FreeCAD.Vector(float(p[0]), float(p[1]), float(p[2]))


PROJECT_ITERS = 8          # Gauss–Newton steps of a warm-started projection
PROJECT_TOL = 1e-10        # mm: its last step


MAX_SAMPLE_EDGE = 0.4      # mm: sample spacing on faces the tessellation leaves sparse
MAX_EXTRA_SAMPLES = 1e5    # the spacing grows with the wheel's area beyond this many samples


def _face_grid(f, verts, tris, h: float):
    """Points on face f about h apart: a grid in its (u, v) range, steps h over the largest
    speed of the surface in each direction, kept where the face's tessellation (vertices,
    triangles) covers it in (u, v); (points, outward normals, areas |S_u × S_v| du dv)."""
    surf = f.Surface
    u0, u1, v0, v1 = f.ParameterRange
    speed_u, speed_v = 1e-12, 1e-12
    for u in np.linspace(u0, u1, 5):
        for v in np.linspace(v0, v1, 5):
            speed_u = max(speed_u, surf.getDN(float(u), float(v), 1, 0).Length)
            speed_v = max(speed_v, surf.getDN(float(u), float(v), 0, 1).Length)
    nu = max(2, int(math.ceil((u1 - u0) * speed_u / h)))
    nv = max(2, int(math.ceil((v1 - v0) * speed_v / h)))
    du, dv = (u1 - u0) / nu, (v1 - v0) / nv
    gu = u0 + du * (0.5 + np.arange(nu))
    gv = v0 + dv * (0.5 + np.arange(nv))
    uv = np.array([surf.parameter(_fv(p)) for p in verts])
    periods = [surf.UPeriod() if surf.isUPeriodic() else None,
               surf.VPeriod() if surf.isVPeriodic() else None]
    inside = np.zeros((nu, nv), dtype=bool)
    for tri in tris:
        c = uv[tri].copy()
        for axis, period in enumerate(periods):
            if period and np.ptp(c[:, axis]) > 0.5 * period:    # a triangle across the seam
                c[c[:, axis] < c[:, axis].mean(), axis] += period
        shifts = [(0.0, 0.0)]
        for axis, period in enumerate(periods):
            if period:
                shifts += [(-period, 0.0) if axis == 0 else (0.0, -period)]
        for su, sv in shifts:
            cc = c + (su, sv)
            i0, i1 = np.searchsorted(gu, [cc[:, 0].min(), cc[:, 0].max()])
            j0, j1 = np.searchsorted(gv, [cc[:, 1].min(), cc[:, 1].max()])
            if i1 <= i0 or j1 <= j0:
                continue
            U, V = np.meshgrid(gu[i0:i1], gv[j0:j1], indexing="ij")
            (ax, ay), (bx, by), (cx, cy) = cc
            det = (by - cy) * (ax - cx) + (cx - bx) * (ay - cy)
            if abs(det) < 1e-300:
                continue
            l1 = ((by - cy) * (U - cx) + (cx - bx) * (V - cy)) / det
            l2 = ((cy - ay) * (U - cx) + (ax - cx) * (V - cy)) / det
            inside[i0:i1, j0:j1] |= (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
    pts, nrm, area = [], [], []
    for i, j in zip(*np.nonzero(inside)):
        u, v = float(gu[i]), float(gv[j])
        d_u, d_v = surf.getDN(u, v, 1, 0), surf.getDN(u, v, 0, 1)
        pts.append(_vec(surf.value(u, v)))
        nrm.append(_vec(f.normalAt(u, v)))
        area.append(d_u.cross(d_v).Length * du * dv)
    return np.array(pts).reshape(-1, 3), np.array(nrm).reshape(-1, 3), np.array(area)


BOUNDARY_STEP = 0.05       # mm: spacing of the points standing for a face's boundary


def _boundary_points(verts, tris):
    """(points on the boundary of a face's tessellation, half their largest spacing): the
    triangle edges used once (the seam of a periodic face counts too), each cut into pieces
    of at most BOUNDARY_STEP."""
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    edges = uniq[counts == 1]
    if not len(edges):
        return np.empty((0, 3)), 0.0
    a, b = verts[edges[:, 0]], verts[edges[:, 1]]
    pieces = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / BOUNDARY_STEP)).astype(int)
    seg = np.repeat(np.arange(len(edges)), pieces + 1)
    frac = np.concatenate([np.linspace(0.0, 1.0, n + 1) for n in pieces])
    pts = a[seg] + frac[:, None] * (b[seg] - a[seg])
    half = 0.5 * float((np.linalg.norm(b - a, axis=1) / pieces).max())
    return pts, half


def _clearance(points, boundary, half):
    """How far each point of a face lies from the face's boundary, at least: the distance to
    the nearest boundary point less half the longest boundary segment and the tessellation's
    chordal tolerance, twice (0 where that is negative or the boundary is unknown)."""
    if not len(boundary):
        return np.zeros(len(points))
    from scipy.spatial import cKDTree
    d, _ = cKDTree(boundary).query(points)
    return np.maximum(d - half - 2 * TESSELLATION, 0.0)


class Samples:
    """Points on every face of a solid (its own frame): coordinates, approximate normals
    (from the tessellation, out of the solid), the area each stands for, and its face."""

    def __init__(self, shape, tolerance: float = TESSELLATION):
        self.shape = shape
        self.faces = list(shape.Faces)
        pts, nrm, area, face, clear = [], [], [], [], []
        self.gridded = set()            # faces sampled on a grid (sparse tessellation)
        # a tessellation follows the curvature: a plane or a cone gets triangles many mm long
        # (22 mm on the driven wheel's end face of Table 1 No. 2), which would leave a tooth
        # end or a wall there unseen; a face with fewer samples than one per max_edge² gets a
        # grid of them (flank faces are dense already)
        total = sum(f.Area for f in self.faces)
        self.max_edge = max(MAX_SAMPLE_EDGE, math.sqrt(total / MAX_EXTRA_SAMPLES))
        for k, f in enumerate(self.faces):
            verts, tris = f.tessellate(tolerance)
            if not verts or not tris:
                continue
            v = np.array([[p.x, p.y, p.z] for p in verts])
            t = np.array(tris, dtype=int)
            cross = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
            n = np.zeros_like(v)
            a = np.zeros(len(v))
            for c in range(3):
                np.add.at(n, t[:, c], cross)
                np.add.at(a, t[:, c], 0.5 * np.linalg.norm(cross, axis=1) / 3.0)
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
            # tessellation triangles follow the face orientation (outward for a solid)
            ref = f.normalAt(*f.Surface.parameter(verts[len(verts) // 2]))  # face-oriented
            if np.dot(n[len(verts) // 2], _vec(ref)) < 0:
                n = -n
            bound = _boundary_points(v, t)
            if f.Area > len(v) * self.max_edge ** 2:      # sparse: a plane, a cone, …
                # the tessellation's points stay (they trace the edges) without area, a
                # grid of points max_edge apart carries the face's area
                g, gn, ga = _face_grid(f, v, t, self.max_edge)
                self.gridded.add(k)
                v, n, a = np.vstack([v, g]), np.vstack([n, gn]), np.concatenate([0 * a, ga])
            pts.append(v)
            nrm.append(n)
            area.append(a)
            face.append(np.full(len(v), k))
            clear.append(_clearance(v, *bound))
        self.points = np.concatenate(pts)
        self.clearance = np.concatenate(clear)
        self.normals = np.concatenate(nrm)
        self.area = np.concatenate(area)
        self.face = np.concatenate(face)
        from scipy.spatial import cKDTree
        self.tree = cKDTree(self.points)
        # sample spacing: how far a surface point can be from its nearest sample (the 99th
        # percentile of the distances between neighbouring samples)
        d, _ = self.tree.query(self.points, k=2)
        self.spacing = float(np.percentile(d[:, 1], 99))

    def exact(self, k: int, q: np.ndarray, sample: Optional[int] = None):
        """(signed distance of q to face k's surface — > 0 on its outer side —, foot point,
        outward normal, whether the foot lies on the face).  ``sample``: a sample of face k
        near q; a foot closer to it than its clearance lies on the face without asking OCC
        (``isPartOfDomain`` took a fifth of a drive check)."""
        f = self.faces[k]
        u, v = f.Surface.parameter(_fv(q))
        foot = f.Surface.value(u, v)
        n = _vec(f.normalAt(u, v))          # normalAt follows the face orientation
        foot = _vec(foot)
        on = sample is not None and \
            np.linalg.norm(foot - self.points[sample]) < self.clearance[sample]
        return float(np.dot(q - foot, n)), foot, n, bool(on or f.isPartOfDomain(u, v))

    def project_from(self, k: int, q: np.ndarray, uv=None) -> Optional[tuple]:
        """(signed distance of q to face k's surface, outward normal, (u, v) of the foot) by
        Gauss–Newton from a nearby foot's (u, v): a few evaluations of the surface and its
        first derivatives, where OCC's ``Surface.parameter`` (a global search) takes 1–3 ms;
        ``uv`` None starts from that global search.  None where it does not converge."""
        f = self.faces[k]
        surf = f.Surface
        u, v = surf.parameter(_fv(q)) if uv is None else (float(uv[0]), float(uv[1]))
        for _ in range(PROJECT_ITERS):
            r = q - _vec(surf.value(u, v))
            su, sv = _vec(surf.getDN(u, v, 1, 0)), _vec(surf.getDN(u, v, 0, 1))
            a11, a12, a22 = su @ su, su @ sv, sv @ sv
            b1, b2 = su @ r, sv @ r
            det = a11 * a22 - a12 * a12
            if not det > 1e-24:
                return None
            du, dv = (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det
            u, v = u + du, v + dv
            if math.sqrt(a11) * abs(du) + math.sqrt(a22) * abs(dv) < PROJECT_TOL:
                foot = _vec(surf.value(u, v))
                n = _vec(f.normalAt(u, v))
                return float(np.dot(q - foot, n)), n, (u, v)
        return None


class DriveSimulator:
    """Both wheels (own frames) sampled once; the driven rest angles at any driving angle."""

    def __init__(self, params: PairParameters, wheels: Optional[Dict[int, Any]] = None):
        model = _model()
        self.params = params
        t0 = time.perf_counter()
        if wheels is None:
            wheels = {j: model.build_wheel(params, j) for j in (1, 2)}
        self.wheels = wheels
        self.build_seconds = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.s1 = Samples(wheels[1])
        self.s2 = Samples(wheels[2])
        self.sample_seconds = time.perf_counter() - t0
        f2 = asm.driven_frame(params)
        self.u2, self.O2 = f2.axis, f2.origin
        # the driven turn the design's backlash allows, and a band wide enough to see it
        self.lever = self._lever_estimate()
        # the flank's own rate at mid-range: |n·(u2 × (M − O2))| (core.params.backlash_lever)
        self.carry_rate = CARRY_RATE * params.backlash_lever
        self.band = REFINE_BAND + 2.0 * params.backlash_angle * self.lever
        # coarse distances err by up to about κ·spacing²/8 on a face of curvature κ ≈ 1/r
        self.exact_band = 0.01 + self.s1.spacing ** 2 / (8 * params.r) \
            + params.backlash_angle * self._lever_estimate()
        # the bands without the backlash's turn: where the samples are measured again at a
        # sampled rest (RELINEARISE), the turn left is that of a pair without backlash
        self.rest_band = max(self.exact_band - params.backlash_angle * self.lever,
                             REFINE_BAND)
        # how far the continuous touch angle may lie from the sampled one where a face of the
        # touch was sampled on the grid: samples h apart there miss the touch point of a face
        # of radius ≥ r by up to (h/√2)²/(2r) in distance, twice that taken as the bound (plus
        # MAX_REFINE); the densely tessellated flanks keep MAX_REFINE
        h = max(self.s1.max_edge, self.s2.max_edge)
        self.max_refine_grid = MAX_REFINE + 2.0 * h ** 2 / (4 * params.r) / max(self.lever,
                                                                                1e-9)

    def _lever_estimate(self) -> float:
        """Distance of the mid-range meshing point from the driven axis (mm per rad)."""
        p = self.params
        m = asm.meshing_point(p, 0.5 * (p.t1s + p.t1e))
        return float(np.linalg.norm(np.cross(self.u2, m - self.O2)))

    # -- placements ---------------------------------------------------------------------------
    def driven_to_driving(self, phi: float, delta: float = 0.0):
        """(R, c): driven-frame point q → driving-frame point R·q + c at driving angle φ with
        the driven wheel at ψ_nom + δ."""
        p = self.params
        d1 = asm.driving_placement(p, phi)
        d2 = asm.driven_placement(p, phi)
        rot_delta = _axis_rotation(self.u2, delta)
        R2 = rot_delta @ d2.rotation
        c2 = self.O2 + rot_delta @ (d2.origin - self.O2)
        R1t = d1.rotation.T
        return R1t @ R2, R1t @ (c2 - d1.origin)

    # -- signed distances -----------------------------------------------------------------
    def _candidates(self, phi: float, delta: float, band: Optional[float] = None,
                    wide: bool = True):
        """Driven samples near the driving surface at (φ, δ) (coarse signed distance below
        ``band``, default the search band; ``wide``: at least the search band, which grows
        with the backlash): indices, driving-frame points, coarse signed distances, nearest
        driving sample."""
        band = self.band if band is None else (max(band, self.band) if wide else band)
        R, c = self.driven_to_driving(phi, delta)
        q = self.s2.points @ R.T + c
        lo = self.s1.points.min(axis=0) - band
        hi = self.s1.points.max(axis=0) + band
        idx = np.nonzero(np.all((q >= lo) & (q <= hi), axis=1))[0]
        dist, near = self.s1.tree.query(q[idx], distance_upper_bound=max(0.5, 5 * band))
        ok = np.isfinite(dist)
        idx, near = idx[ok], near[ok]
        sd = np.einsum("ij,ij->i", q[idx] - self.s1.points[near], self.s1.normals[near])
        keep = sd < band
        return idx[keep], q[idx[keep]], sd[keep], near[keep], (R, c)

    def _exact(self, q, near):
        """Exact signed distances of driving-frame points q to the driving solid: projected on
        the face of their nearest sample; a foot off that face (the point lies beyond the
        face's edge) tries the faces of the next nearest samples, and beyond a convex edge
        (no face takes the foot) the distance to the nearest of those faces decides."""
        out = np.empty(len(q))
        normals = np.empty((len(q), 3))
        for m in range(len(q)):
            k = int(self.s1.face[near[m]])
            sd, foot, n, on_face = self.s1.exact(k, q[m], int(near[m]))
            if not on_face or sd < -DEEP:
                sd, n = self._exact_near_edge(q[m], k, sd, n, on_face)
            out[m] = sd
            normals[m] = n
        return out, normals

    def _exact_near_edge(self, x, k0, sd0, n0, on0):
        _d, nb = self.s1.tree.query(x, k=8)
        faces = list(dict.fromkeys([k0] + [int(self.s1.face[i]) for i in np.atleast_1d(nb)]))
        best = None
        for k in faces:
            sd, _foot, n, on_face = (sd0, None, n0, on0) if k == k0 else self.s1.exact(k, x)
            if on_face and (best is None or abs(sd) < abs(best[0])):
                best = (sd, n)
        if best is not None and best[0] >= -DEEP:
            return best
        v = Part.Vertex(_fv(x))
        if best is None:
            # beyond a convex edge (no face takes the foot): outside, by the distance to the
            # nearest face, unless it lies on it
            d, pts, _info = self.s1.faces[k0].distToShape(v)
            inside = self.wheels[1].isInside(_fv(x), 1e-9, True) if d < 1e-7 else False
        else:
            # deep: the classifier decides the side; outside, the distance is the solid's
            # (another face than these may be the nearest)
            inside = self.wheels[1].isInside(_fv(x), 1e-9, True)
            d, pts, _info = (self.s1.faces[k0] if inside else self.wheels[1]).distToShape(v)
        foot = _vec(pts[0][0])
        n = (x - foot) / d * (-1.0 if inside else 1.0) if d > 1e-12 else n0
        return (-d if inside else d), n

    def _rate(self, phi, q_driving, n_driving):
        """∂sd/∂δ: the driven point moves by u2 × (x − O2) per unit δ (assembly frame)."""
        p = self.params
        d1 = asm.driving_placement(p, phi)
        x = q_driving @ d1.rotation.T + d1.origin
        vel = np.cross(self.u2, x - self.O2) @ d1.rotation       # back to the driving frame
        return np.einsum("ij,ij->i", n_driving, vel)

    def state(self, phi: float, delta: float = 0.0, band: Optional[float] = None,
              wide: bool = True):
        """Exact signed distances and rates of the driven points whose coarse distance to the
        driving surface is below ``band`` (default: the refinement band; ``wide``: at least
        the search band)."""
        band = self.band if band is None else band
        idx, q, sd_c, near, _ = self._candidates(phi, delta, band, wide)
        keep = sd_c < band
        idx, q, near = idx[keep], q[keep], near[keep]
        sd, n = self._exact(q, near)
        rate = self._rate(phi, q, n)
        return {"index": idx, "q": q, "sd": sd, "rate": rate, "near": near,
                "area": self.s2.area[idx]}

    # -- rest angles ----------------------------------------------------------------------
    def _bounds(self, st):
        """(δ_max, δ_min) from the linearised touch angles of the points of a state."""
        rate, sd = st["rate"], st["sd"]
        # only points that a turn moves towards or away from the driving surface bound δ (a
        # point sliding along it, |rate| small, is interference a turn cannot remove)
        eps = self.carry_rate
        down = rate < -eps                     # carries forward: bounds δ from above
        up = rate > eps
        tau = np.full(len(sd), np.nan)
        tau[down | up] = -sd[down | up] / rate[down | up]
        dmax = float(np.min(tau[down])) if down.any() else None
        dmin = float(np.max(tau[up])) if up.any() else None
        kmax = int(np.nonzero(down)[0][np.argmin(tau[down])]) if down.any() else None
        kmin = int(np.nonzero(up)[0][np.argmax(tau[up])]) if up.any() else None
        return dmax, dmin, kmax, kmin, tau

    def _refine_touch(self, phi, delta, st, k, sense):
        """Continuous minimum (sense +1) / maximum (−1) of the touch angle over the driven face
        around sample k of a state: Nelder–Mead in that face's (u, v)."""
        from scipy.optimize import minimize
        face = self.s2.faces[int(self.s2.face[st["index"][k]])]
        R, c = self.driven_to_driving(phi, delta)
        q0_local = self.s2.points[st["index"][k]]
        u0, v0 = face.Surface.parameter(_fv(q0_local))
        near = int(st["near"][k])
        k1 = int(self.s1.face[near])

        u_lo, u_hi, v_lo, v_hi = face.ParameterRange
        warm = [None]              # (u, v) of the last foot on the driving face

        def tau(x, trimmed):
            # on the face, not only on its surface: a generated flank's surface runs on
            # beyond the tooth (its pad rows), where it touches nothing of the solid.  The
            # trim is asked of OCC (0.5 ms a point) only when the search ends off it
            if not (u_lo <= x[0] <= u_hi and v_lo <= x[1] <= v_hi) or \
                    (trimmed and not face.isPartOfDomain(float(x[0]), float(x[1]))):
                return 1e3
            ql = _vec(face.Surface.value(float(x[0]), float(x[1])))
            q = R @ ql + c
            got = self.s1.project_from(k1, q, warm[0])
            if got is None and warm[0] is not None:       # from OCC's foot instead
                got = self.s1.project_from(k1, q)
            if got is None:
                sd, _f, n, _on = self.s1.exact(k1, q)
                warm[0] = None
            else:
                sd, n, warm[0] = got
            r = float(self._rate(phi, q[None, :], n[None, :])[0])
            # a carrying point only, as in _bounds: a point that a turn barely moves along
            # its normal is interference a turn cannot clear, never a rest
            if sense * r >= -self.carry_rate:
                return 1e3
            return sense * (-sd / r)
        span = 0.05 * self.params.r
        # (u, v) step of about `span` mm
        du = span / max(face.Surface.getDN(u0, v0, 1, 0).Length, 1e-9)
        dv = span / max(face.Surface.getDN(u0, v0, 0, 1).Length, 1e-9)
        for trimmed in (False, True):
            warm[0] = None
            res = minimize(tau, [u0, v0], args=(trimmed,), method="Nelder-Mead",
                           options={"initial_simplex": [[u0, v0], [u0 + du, v0], [u0, v0 + dv]],
                                    "xatol": 1e-9, "fatol": 1e-10, "maxiter": 200})
            if res.fun < 1e2 and (trimmed or face.isPartOfDomain(float(res.x[0]),
                                                                 float(res.x[1]))):
                ref = float(sense * res.fun)
                return ref if self._touches(phi, delta + ref, face, res.x) else None
        return None

    def _touches(self, phi, delta, face, x) -> bool:
        """Whether the driven face's point at (u, v) = x touches the driving solid at (φ, δ):
        its exact signed distance to the solid (other faces and the classifier asked where
        the foot on the nearest face leaves that face) within TOUCH_TOL.  The touch angle is
        minimised against one driving face's surface, which runs on beyond the face: a
        minimum found on that extension touches nothing and is dropped."""
        R, c = self.driven_to_driving(phi, delta)
        q = R @ _vec(face.Surface.value(float(x[0]), float(x[1]))) + c
        _d, near = self.s1.tree.query(q)
        sd, _n = self._exact(q[None, :], np.array([near]))
        return abs(float(sd[0])) <= TOUCH_TOL

    def state_of(self, phi: float, delta: float, index) -> Dict[str, Any]:
        """Exact signed distances and rates of the given driven samples at (φ, δ)."""
        R, c = self.driven_to_driving(phi, delta)
        q = self.s2.points[index] @ R.T + c
        _d, near = self.s1.tree.query(q)
        sd, n = self._exact(q, near)
        return {"index": np.asarray(index), "q": q, "sd": sd, "rate": self._rate(phi, q, n),
                "near": near, "area": self.s2.area[index]}

    @staticmethod
    def _pick(bounds, sense):
        """(bound, its point) of a ``_bounds`` result: δ_max for sense +1, δ_min for −1."""
        return (bounds[0], bounds[2]) if sense > 0 else (bounds[1], bounds[3])

    def _clearance_turn(self, phi: float, sense: int) -> Optional[float]:
        """A first driven turn towards the flanks when no carrying flank lies within the
        refinement band at the nominal place (a clearance wider than the design's backlash:
        stand-ins, worn or relieved teeth): the band grows up to half a driven pitch of travel
        at the mid-range lever, and the linearised touch angle is taken, then taken again from
        there (a turn that large is far from linear), until the flank is within the band."""
        base = 0.0
        limit = self.lever * math.pi / self.params.N2
        for _ in range(6):
            band = self.exact_band
            while True:
                d, _k = self._pick(self._bounds(self.state(phi, base, band)), sense)
                if d is not None or band >= limit:
                    break
                band = min(4.0 * band, limit)
            if d is None:
                return None if base == 0.0 else base
            if band <= self.exact_band:
                return base
            base += d
        return base

    def rest_angles(self, phi: float) -> Dict[str, Any]:
        """δ_max (forward rest), δ_min (reverse rest) and the nominal state at φ."""
        st0 = self.state(phi, 0.0, self.exact_band)
        out = {"nominal": st0}
        bounds = self._bounds(st0)
        for key, sense in (("max", +1), ("min", -1)):
            base, st_b = 0.0, st0
            d, k = self._pick(bounds, sense)
            if d is None:
                # nothing carries within the band: the driven wheel has clearance; turn it
                # towards the flanks first and measure from there
                turn = self._clearance_turn(phi, sense)
                if turn is not None:
                    base = turn
                    st_b = self.state(phi, base, self.exact_band)
                    d, k = self._pick(self._bounds(st_b), sense)
            if d is None:
                out[key], out[f"state_{key}"] = None, st0
                continue
            for _ in range(RELINEARISE_STEPS):
                # a sampled rest far from where its touch angle was linearised (a backlash:
                # 1.7 mrad from the nominal place on No. 2 with j = 0.05 mm): the samples
                # measured again there before the continuous refinement, which is only as
                # good as the linearisation (the distance's second order left rests up to
                # 40 µrad early)
                if abs(d) * self.lever <= RELINEARISE:
                    break
                # near the rest, the band of a pair without backlash
                st_n = self.state(phi, base + d, self.rest_band, wide=False)
                d_n, k_n = self._pick(self._bounds(st_n), sense)
                if d_n is None:
                    break
                base, st_b, d, k = base + d, st_n, d_n, k_n
            for _restart in range(RESTARTS + RELINEARISE_STEPS + 1):
                delta, st = self._rest_from(phi, base, st_b, d, k, sense)
                carrying = sense * st["rate"] < -self.carry_rate
                touching = (carrying & (st["sd"] <= CONTACT_TOL)).any()
                if touching and abs(delta - base) * self.lever <= RELINEARISE:
                    break
                # nothing carrying touches at this rest: the bound came from a point whose
                # distance is far from linear in δ (its nearest driving face changes on the
                # way: a driven tooth corner passing the mate's tip cone); or the refined
                # rest lies far from where the touch angles were linearised.  Measured again
                # from there
                st_n = self.state(phi, delta, self.exact_band)
                d_n, k_n = self._pick(self._bounds(st_n), sense)
                if d_n is None:
                    break
                base, st_b, d, k = delta, st_n, d_n, k_n
            out[key], out[f"state_{key}"] = float(delta), st
        return out

    def _seeds(self, st, k, sense):
        """Samples to refine the touch angle from: the limiting one k, then the next most
        limiting carrying samples (touch angle within SEED_WINDOW of k's) at least
        SEED_SPACING from every seed taken, at most SEEDS in all."""
        _dmax, _dmin, _kmax, _kmin, tau = self._bounds(st)
        rate = st["rate"]
        carrying = (rate < -self.carry_rate) if sense > 0 else (rate > self.carry_rate)
        ext = sense * tau[k]
        cand = np.nonzero(carrying & np.isfinite(tau) & (sense * tau <= ext + SEED_WINDOW))[0]
        cand = cand[np.argsort(sense * tau[cand], kind="stable")]
        pts = self.s2.points[st["index"]]
        seeds = [int(k)]
        for i in cand:
            if len(seeds) >= SEEDS:
                break
            if min(np.linalg.norm(pts[i] - pts[j]) for j in seeds) >= SEED_SPACING:
                seeds.append(int(i))
        return seeds

    def _rest_from(self, phi, base, st_b, d, k, sense):
        """(δ, state at δ): the rest from the sampled bound d of point k of the state st_b
        (measured at δ = base): refined continuously, checked on the points predicted to
        come near the driving surface."""
        # the continuous extremum from the limiting sample and from the next best samples
        # elsewhere along the contact: the touch angle has a long narrow valley along the
        # contact line, and samples 0.1 mm apart can lie off its floor where it is deepest
        # (60° example, φ = 0.524, reverse: the limiting sample sat at the meshing point, the
        # flanks touched 0.12–0.17 mm from it, 40 µrad earlier)
        step0 = d
        for kk in self._seeds(st_b, k, sense):
            ref = self._refine_touch(phi, base, st_b, kk, sense)
            # the continuous minimum refines the sampled bound: it lies close to it (a far
            # value is a minimiser that left the contact region)
            gridded = int(self.s2.face[st_b["index"][kk]]) in self.s2.gridded or \
                int(self.s1.face[st_b["near"][kk]]) in self.s1.gridded
            if ref is None or abs(ref - d) > (self.max_refine_grid if gridded else MAX_REFINE):
                continue
            step0 = min(step0, ref) if sense > 0 else max(step0, ref)
        delta = base + step0
        # check at the rest: the points predicted to come near the driving surface there
        predicted = st_b["sd"] + st_b["rate"] * step0
        index = st_b["index"][predicted < CONTACT_TOL + 4 * TOUCH_TOL]
        st = st_b
        for _ in range(4):
            st = self.state_of(phi, delta, index)
            carrying = sense * st["rate"] < -self.carry_rate
            if not carrying.any():
                break
            worst = float(st["sd"][carrying].min())
            if worst >= -TOUCH_TOL:
                break
            # a point still inside: move on by its linearised touch angle (a turn that
            # large would not remove it: interference a turn cannot clear)
            kk = np.nonzero(carrying)[0][np.argmin(st["sd"][carrying])]
            step = -st["sd"][kk] / st["rate"][kk]
            if abs(step) > MAX_REFINE:
                break
            delta += step
        return delta, st

    # -- one position -------------------------------------------------------------------
    def measure(self, phi: float) -> Dict[str, Any]:
        p = self.params
        t0 = time.perf_counter()
        r = self.rest_angles(phi)
        st0 = r["nominal"]
        pen = np.maximum(0.0, -st0["sd"])
        row = {
            "phi": float(phi),
            "psi_nominal": -phi / p.i,
            "delta_forward": r["max"],
            "delta_reverse": r["min"],
            "psi_forward": None if r["max"] is None else -phi / p.i + r["max"],
            "psi_reverse": None if r["min"] is None else -phi / p.i + r["min"],
            "backlash": (r["max"] - r["min"]) if r["max"] is not None and r["min"] is not None
            else None,
            "interference_volume": float(np.sum(pen * st0["area"])),
            "penetration": float(pen.max()) if pen.size else 0.0,
        }
        for key, name in (("max", "forward"), ("min", "reverse")):
            curve, sign = (1, -1) if key == "max" else (2, +1)
            c = self._contact(phi, r[f"state_{key}"], curve, rate_sign=sign)
            if r[key] is not None and c.get("points"):
                c.update(self._contact_exact(phi, r[key], r[f"state_{key}"], curve, sign))
                # where no walk reached the touch (it lies on another face than the meshing
                # point's foot: far from M where σ is large), the samples' figure stands
                c["offset_from"] = "B-rep" if c["offset"] is not None else "samples"
                if c["offset"] is None:
                    c["offset"] = c["offset_sampled"]
            row[f"contact_{name}"] = c
        row["seconds"] = time.perf_counter() - t0
        return row

    def _contact(self, phi, st, curve, rate_sign):
        """Touching driven points of the carrying flank pair and their distance from the
        analytic meshing points of that pair (docs/math.md §4)."""
        p = self.params
        touch = (st["sd"] <= st["sd"].min() + CONTACT_TOL) & (rate_sign * st["rate"] > self.carry_rate)
        if not touch.any():
            return {"points": 0}
        d1 = asm.driving_placement(p, phi)
        x = st["q"][touch] @ d1.rotation.T + d1.origin            # assembly frame
        places = [pt for (c, _k, _t, pt) in asm.contact_places(p, phi) if c == curve]
        if not places:
            return {"points": int(touch.sum())}
        places = np.array(places)
        dist = np.linalg.norm(x[:, None, :] - places[None, :, :], axis=2)   # (points, places)
        per_place = dist.min(axis=0)
        return {"points": int(touch.sum()), "offset_per_place": [float(v) for v in per_place],
                "offset": float(per_place.min()), "offset_sampled": float(per_place.min()),
                "sd_min": float(st["sd"].min())}

    def _gap(self, R, c, face, uv):
        """Exact signed distance to the driving solid of the driven face's point at (u, v)
        (driven frame → driving frame by R, c), and that point (driven frame); +inf off the
        face (its surface runs on beyond it)."""
        x2 = _vec(face.Surface.value(float(uv[0]), float(uv[1])))
        if not face.isPartOfDomain(float(uv[0]), float(uv[1])):
            return math.inf, x2
        q = R @ x2 + c
        _d, near = self.s1.tree.query(q)
        sd, _n = self._exact(q[None, :], np.array([near]))
        return float(sd[0]), x2

    def _contact_exact(self, phi, delta, st, curve, rate_sign):
        """Where the touch lies, measured on the B-rep rather than among the samples: for every
        analytic meshing point M of the carrying flank pair, the driven flank's point nearest
        to M (its foot) and the gap there to the driving solid; where the gap exceeds the
        touch level (TOUCH_TOL, above the rest's least signed distance if that is positive),
        a walk from the foot down
        the gap's gradient on the face to the first point at that level.  The offset is the
        distance from M to that touching point: the distance from M to the contact, at most
        (exactly, when the foot itself touches)."""
        p = self.params
        touch = (st["sd"] <= st["sd"].min() + CONTACT_TOL) & \
            (rate_sign * st["rate"] > self.carry_rate)
        faces = sorted({int(k) for k in self.s2.face[st["index"][touch]]})
        # touching: within TOUCH_TOL of the driving surface (the rest admits that much
        # overlap), or of the closest approach where the closest point is clear
        level = max(float(st["sd"].min()), 0.0) + TOUCH_TOL
        R, c = self.driven_to_driving(phi, delta)
        d1 = asm.driving_placement(p, phi)
        places = [(t, pt) for (cv, _k, t, pt) in asm.contact_places(p, phi) if cv == curve]
        out = []
        for t, M in places:
            m2 = R.T @ (d1.rotation.T @ (np.asarray(M) - d1.origin) - c)   # driven frame
            best = None
            for k in faces:
                face = self.s2.faces[k]
                uv = face.Surface.parameter(_fv(m2))
                if not face.isPartOfDomain(*uv):
                    continue
                foot = _vec(face.Surface.value(*uv))
                if best is None or np.linalg.norm(foot - m2) < best[0]:
                    best = (float(np.linalg.norm(foot - m2)), face, np.array(uv, float))
            s1, s2 = sl.sliding_rates(p, np.array([t]))
            entry = {"t": float(t), "sigma": float(max(abs(s1[0]), abs(s2[0])))}
            if best is None:
                out.append(entry)
                continue
            dist, face, uv = best
            gap, x = self._gap(R, c, face, uv)
            entry.update(foot_mm=dist, gap_at_foot_mm=gap)
            point = x if gap <= level else self._walk_to_touch(R, c, face, uv, gap, level)
            if point is not None:
                entry["offset_mm"] = float(np.linalg.norm(point - m2))
            out.append(entry)
        found = [e["offset_mm"] for e in out if "offset_mm" in e]
        return {"places": out, "offset": min(found) if found else None,
                "touch_level_mm": level}

    def _walk_to_touch(self, R, c, face, uv, gap0, level, reach=0.5, turns=3):
        """From (u, v) down the gap's gradient on the face to the first point whose gap is at
        most ``level``: steps doubling from 2 µm (up to ``reach`` mm) until the gap reaches
        the level or rises again; a rise brackets the line's least gap (scipy's bounded
        minimiser, to 0.1 µm), from which the walk turns down the gradient there (``turns``
        times) if it is still above the level.  The crossing is bisected to 0.1 µm, so the
        point returned (driven frame) is at the level; None if there is none."""
        from scipy.optimize import minimize_scalar
        for _ in range(turns):
            step = self._descent(R, c, face, uv)
            if step is None:
                return None

            def gap(s, uv=uv, step=step):
                g = self._gap(R, c, face, uv + s * step)[0]
                return g if math.isfinite(g) else 1e3        # off the face: far away
            prev, lo, g_lo, s = 0.0, 0.0, gap0, 0.002
            g = gap(s)
            while level < g <= g_lo and s < reach:
                prev, lo, g_lo, s = lo, s, g, min(2 * s, reach)
                g = gap(s)
            if g > level:
                if g <= g_lo:
                    return None                       # still falling at the reach
                m = minimize_scalar(gap, bounds=(prev, s), method="bounded",
                                    options={"xatol": 1e-4})
                if m.fun > level:                     # turn down the gradient from there
                    uv, gap0 = uv + m.x * step, float(m.fun)
                    continue
                lo, s = (lo if lo < m.x else prev), m.x
            while s - lo > 1e-4:                      # above the level at lo, not at s
                mid = 0.5 * (lo + s)
                lo, s = (lo, mid) if gap(mid) <= level else (mid, s)
            return self._gap(R, c, face, uv + s * step)[1]
        return None

    def _descent(self, R, c, face, uv):
        """Unit steepest-descent direction of the gap on the face at (u, v), as a (u, v) step
        per mm (central differences 1 µm apart), or None where the gap is flat or a
        difference leaves the face."""
        S = face.Surface
        u0, v0 = float(uv[0]), float(uv[1])
        J = np.array([_vec(S.getDN(u0, v0, 1, 0)), _vec(S.getDN(u0, v0, 0, 1))]).T   # 3 × 2
        h = 1e-3
        grad = np.zeros(2)
        for a in range(2):
            e = np.zeros(2)
            e[a] = h / max(np.linalg.norm(J[:, a]), 1e-12)
            grad[a] = (self._gap(R, c, face, uv + e)[0] - self._gap(R, c, face, uv - e)[0]) \
                / (2 * e[a])
        if not np.all(np.isfinite(grad)):
            return None                      # at the face's edge: a difference left the face
        step = -np.linalg.solve(J.T @ J, grad)
        length = np.linalg.norm(J @ step)
        return None if length < 1e-15 else step / length

    def boolean_common(self, phi: float, delta: float = 0.0) -> float:
        """OCC boolean common of the placed solids [mm³] (the B-rep confirmation)."""
        model = _model()
        a = self.wheels[1].copy()
        a.Placement = model.wheel_placement(self.params, 1, phi)
        b = self.wheels[2].copy()
        pl = model.wheel_placement(self.params, 2, phi)
        turn = FreeCAD.Placement(FreeCAD.Vector(), FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1),
                                                                     math.degrees(delta)))
        b.Placement = pl.multiply(turn)
        return float(a.common(b).Volume)


def _axis_rotation(axis, angle) -> np.ndarray:
    """Rotation matrix by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    a = np.asarray(axis, float)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


# ---------------------------------------------------------------------------------------------
def drive(params: PairParameters, steps: int = 24, phi0: Optional[float] = None,
          wheels: Optional[Dict[int, Any]] = None, confirm: bool = True,
          progress: Optional[Callable[[int, int], None]] = None) -> Dict[str, Any]:
    """The drive simulation over one meshing cycle of K = ``steps`` steps, with its summary."""
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 2:
        raise DesignError("steps", steps, "an integer ≥ 2", "a meshing cycle needs two steps")
    p = params
    t_all = time.perf_counter()
    sim = DriveSimulator(p, wheels)
    pitch = 2 * math.pi / p.N1
    phi0 = p.t1s if phi0 is None else float(phi0)
    phis = phi0 + pitch * np.arange(steps + 1) / steps
    rows = []
    for k, phi in enumerate(phis):
        rows.append(sim.measure(float(phi)))
        if progress:
            progress(k + 1, len(phis))
    result = {"design": p.name, "steps": steps, "phi0": float(phi0), "pitch": pitch,
              "ratio": p.i, "rows": rows, "build_seconds": sim.build_seconds,
              "sample_seconds": sim.sample_seconds, "samples": [len(sim.s1.points),
                                                                len(sim.s2.points)],
              "backlash_design": p.backlash_angle,
              "tolerances": {"touch_mm": TOUCH_TOL, "tessellation_mm": TESSELLATION}}
    result.update(summarise(p, rows))
    if confirm:
        # OCC's boolean of two solids whose flanks touch along a line (tangent faces, the
        # nominal place of a conjugate pair) does not finish; a driven wheel turned by a
        # quarter pitch cuts the driving one transversally, which it computes reliably
        t0 = time.perf_counter()
        turn = math.pi / (2 * p.N2)
        result["confirm"] = {
            "drive_test": {"phi": rows[0]["phi"], "turn": turn,
                           "volume_ahead": sim.boolean_common(rows[0]["phi"], -turn),
                           "volume_behind": sim.boolean_common(rows[0]["phi"], +turn)},
            "seconds": time.perf_counter() - t0}
    result["seconds"] = time.perf_counter() - t_all
    result["verdict"] = verdict(result)
    return result


def _ratios(phis, psis):
    out = []
    for k in range(len(phis) - 1):
        a, b = psis[k], psis[k + 1]
        out.append(None if a is None or b is None or b == a
                   else -(phis[k + 1] - phis[k]) / (b - a))
    return out


def paper_figures(ratios: List[Optional[float]], i: float) -> Dict[str, Any]:
    """The paper's §3 figures of a series of instant ratios: mean, relative error of the mean,
    largest instant relative error (None where a ratio is missing)."""
    vals = [v for v in ratios if v is not None]
    if not vals or len(vals) < len(ratios):
        return {"mean": None, "mean_rel_error": None, "max_rel_error": None,
                "missing": len(ratios) - len(vals)}
    arr = np.array(vals)
    return {"mean": float(arr.mean()), "mean_rel_error": float(abs(arr.mean() - i) / i),
            "max_rel_error": float(np.max(np.abs(arr - i)) / i), "missing": 0}


def summarise(p: PairParameters, rows) -> Dict[str, Any]:
    phis = [r["phi"] for r in rows]
    fwd = _ratios(phis, [r["psi_forward"] for r in rows])
    rev = _ratios(phis, [r["psi_reverse"] for r in rows])
    for k, r in enumerate(rows[:-1]):
        r["ratio_forward"], r["ratio_reverse"] = fwd[k], rev[k]

    def vals(key):
        return [r[key] for r in rows if r.get(key) is not None]
    e = sl.extrema(p)
    offsets = {}
    for name in ("forward", "reverse"):
        off = [r[f"contact_{name}"].get("offset") for r in rows]
        offsets[name] = max([o for o in off if o is not None], default=None)
    te_f = [r["delta_forward"] for r in rows if r["delta_forward"] is not None]
    te_r = [r["delta_reverse"] for r in rows if r["delta_reverse"] is not None]
    bl = vals("backlash")
    return {
        "sigma_absmax": max(e["sigma1_absmax"], e["sigma2_absmax"]),
        "forward": paper_figures(fwd, p.i),
        "reverse": paper_figures(rev, p.i),
        "positive_drive": all(r["delta_forward"] is not None and r["delta_reverse"] is not None
                              for r in rows),
        "backlash_min": min(bl) if bl else None,
        "backlash_max": max(bl) if bl else None,
        "transmission_error_forward": [min(te_f), max(te_f)] if te_f else None,
        "transmission_error_reverse": [min(te_r), max(te_r)] if te_r else None,
        "interference_max": max(vals("interference_volume"), default=0.0),
        "penetration_max": max(vals("penetration"), default=0.0),
        "contact_offset_max": offsets,
    }


def verdict(res: Dict[str, Any]) -> str:
    """One line: drives yes/no, backlash, largest instant ratio errors, largest interference."""
    def pct(v):
        return "-" if v is None else f"{100 * v:.4f} %"

    def mrad(v):
        return "-" if v is None else f"{1e3 * v:.4f}"
    ok = res["positive_drive"] and (res["backlash_min"] is not None
                                    and res["backlash_min"] > -1e-4)
    return (f"drives: {'yes' if ok else 'no'}; backlash {mrad(res['backlash_min'])} … "
            f"{mrad(res['backlash_max'])} mrad; max instant ratio error forward "
            f"{pct(res['forward']['max_rel_error'])}, reverse "
            f"{pct(res['reverse']['max_rel_error'])}; max interference "
            f"{res['interference_max']:.3g} mm³")


def flank_play(res: Dict[str, Any]):
    """The driven shaft's free range about φ1/i as a function of the driving angle, in the
    rig's sign convention (the driven encoder counts up with φ1: φ2 = φ1/i − δ), periodic over
    the meshing cycle: for ``rig.simulator.RigModel(flank_play=...)``."""
    phis = np.array([r["phi"] for r in res["rows"]])
    d_max = np.array([r["delta_forward"] for r in res["rows"]], dtype=float)
    d_min = np.array([r["delta_reverse"] for r in res["rows"]], dtype=float)
    period = res["pitch"]
    phi0 = phis[0]

    def play(phi1):
        x = np.mod(np.asarray(phi1, float) - phi0, period) + phi0
        return -np.interp(x, phis, d_max), -np.interp(x, phis, d_min)
    return play


def to_json(result: Dict[str, Any]) -> Dict[str, Any]:
    """The result with numpy values made plain and the per-point states left out."""
    def plain(v):
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, np.ndarray):
            return plain(v.tolist())
        if isinstance(v, (np.floating, np.integer)):
            return v.item()
        if isinstance(v, np.bool_):
            return bool(v)
        return v
    return plain(result)


def _f(v, scale=1.0, fmt=".4g"):
    return "-" if v is None else format(scale * v, fmt)


def format_result(res: Dict[str, Any]) -> str:
    """The per-position table, the paper's figures forward and reverse, and the verdict."""
    lines = [f"drive {res['design']}: K = {res['steps']} steps over 2π/N1 = "
             f"{res['pitch'] / DEG:.6g}° ({len(res['rows'])} positions), {res['seconds']:.1f} s "
             f"(solids {res['build_seconds']:.1f} s, samples {res['sample_seconds']:.1f} s)",
             "    φ[°]   TE_fwd[µrad] TE_rev[µrad] backlash[µrad] V∩[mm³]   depth[µm]  "
             "contact fwd/rev from M[µm]"]
    for r in res["rows"]:
        cf, cr = r["contact_forward"], r["contact_reverse"]
        lines.append(f"  {r['phi'] / DEG:7.2f}  {_f(r['delta_forward'], 1e6, '11.3f')}  "
                     f"{_f(r['delta_reverse'], 1e6, '11.3f')}  {_f(r['backlash'], 1e6, '12.3f')}"
                     f"  {r['interference_volume']:.2e}  {1e3 * r['penetration']:9.3f}  "
                     f"{_f(cf.get('offset'), 1e3, '.1f')} / {_f(cr.get('offset'), 1e3, '.1f')}")

    def figs(d):
        return (f"mean {_f(d['mean'], 1.0, '.6f')}, error of the mean "
                f"{_f(d['mean_rel_error'], 100.0, '.5f')} %, largest instant error "
                f"{_f(d['max_rel_error'], 100.0, '.4f')} %")
    lines += [f"  instant ratio (i = {res['ratio']:.6g})  forward: {figs(res['forward'])}",
              f"                          reverse: {figs(res['reverse'])}",
              f"  transmission error      forward {_f(res['transmission_error_forward'][0], 1e6)}"
              f" … {_f(res['transmission_error_forward'][1], 1e6)} µrad, reverse "
              f"{_f(res['transmission_error_reverse'][0], 1e6)} … "
              f"{_f(res['transmission_error_reverse'][1], 1e6)} µrad"
              if res["transmission_error_forward"] and res["transmission_error_reverse"] else
              "  transmission error      -",
              f"  contact                 at most {_f(res['contact_offset_max']['forward'], 1e3)}"
              f" µm (forward) / {_f(res['contact_offset_max']['reverse'], 1e3)} µm (reverse) "
              f"from the analytic meshing points; max |σ| = {res['sigma_absmax']:.4g}"]
    c = res.get("confirm")
    if c:
        d = c["drive_test"]
        lines += [f"  B-rep drive test        driven turned ±{d['turn']:.4g} rad: common "
                  f"{d['volume_ahead']:.3g} / {d['volume_behind']:.3g} mm³ (teeth that push "
                  "each other must collide)"]
    lines.append(res["verdict"])
    return "\n".join(lines)
