"""The test stand of a pair (issue 16): where its parts go, pure numpy (model.stand builds the
solid).  Inputs: the ``[stand]`` section of the design (``core.params.INPUTS``).

Both axes lie in the plane y = 0 of the assembly frame (line-gear-math.md §4: driving axis +Z
through the origin, driven axis u2 through O2), so a base plate parallel to that plane, at
y = −H (``axis_height``), carries every part at the same height.  Along each shaft, behind its
wheel's back (the hub's end, the shaft leaving along −z of the wheel's own frame):

    wheel | clearance | bearing block 1 | span | bearing block 2 | coupling | motor plate | motor
                                                              (driven: encoder plate | encoder)

Each block and plate is a "tombstone" standing on the base: the rectangle |x| ≤ R from the base
up to the axis and a half disc of radius R over it, in the plane ⟂ the shaft (the wheel frame's
x–y plane), extruded along the shaft.  A bearing block holds its bearing (a ``BEARINGS``
preset) in a seat of the bearing's outer diameter, open to the wheel (block 1) or to the
coupling (block 2), with a lip on the other side whose hole clears the inner ring; the motor
plate has the motor's pilot hole and its screw holes (``motor_hole_*``: count, circle
diameter, angle of the first hole from the wheel frame's +x towards +y, diameter), the encoder
plate the encoder's.  The base is the rectangle around every part's footprint plus a margin,
with a screw hole in each corner.  Every hole is widened by the print clearance (2c).

Clearances are checked on oriented boxes (the parts' hulls, the motor and encoder bodies,
couplings and shafts) with the separating-axis test, and against the wheels' envelopes
(``core.shaft``) by the exact point-to-solid-of-revolution distance of points sampled on the
boxes: every static part keeps ``stand_clearance`` from every rotating part it does not hold.
Where the parts of a shaft meet the other wheel or the other shaft's parts, that shaft's chain
moves back along its axis (the driven chain when the two chains meet) in ``PUSH_STEP`` steps.
"""
from __future__ import annotations

import functools
import math
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from . import shaft as S
from .params import DesignError, PairParameters

# preset -> (bore d, outer diameter D, width B) [mm], deep-groove ball bearings (ISO 15)
BEARINGS = {"623": (3.0, 10.0, 4.0), "624": (4.0, 13.0, 5.0), "625": (5.0, 16.0, 5.0),
            "626": (6.0, 19.0, 6.0), "688": (8.0, 16.0, 5.0), "608": (8.0, 22.0, 7.0),
            "6000": (10.0, 26.0, 8.0), "6001": (12.0, 28.0, 8.0)}
LIP = 2.0                 # mm: the bearing seat's shoulder
PUSH_STEP = 2.0           # mm: a chain moves back by this until it is clear
PUSH_MAX = 400.0          # mm: the farthest a chain moves back
SAMPLE = 1.0              # mm: spacing of the points sampled on a box against a wheel
ROLES = {1: "driving", 2: "driven"}


class Box(NamedTuple):
    """An oriented box: centre, axes (columns, 3×3, orthonormal), half extents."""
    centre: np.ndarray
    axes: np.ndarray
    half: np.ndarray

    def surface_points(self, spacing=SAMPLE):
        """(points on the six faces on a grid of at most ``spacing``, the largest distance
        of a face point from its nearest sample)."""
        out, pad = [], 0.0
        for k in range(3):
            i, j = [a for a in range(3) if a != k]
            ni = max(2, int(math.ceil(2 * self.half[i] / spacing)) + 1)
            nj = max(2, int(math.ceil(2 * self.half[j] / spacing)) + 1)
            u = np.linspace(-self.half[i], self.half[i], ni)
            v = np.linspace(-self.half[j], self.half[j], nj)
            uu, vv = np.meshgrid(u, v, indexing="ij")
            pad = max(pad, 0.5 * math.hypot(2 * self.half[i] / (ni - 1),
                                            2 * self.half[j] / (nj - 1)))
            for sgn in (-1.0, 1.0):
                local = np.zeros((uu.size, 3))
                local[:, i], local[:, j], local[:, k] = uu.ravel(), vv.ravel(), sgn * self.half[k]
                out.append(self.centre + local @ self.axes.T)
        return np.concatenate(out), pad


def boxes_overlap(a: Box, b: Box, gap: float = 0.0) -> bool:
    """Separating-axis test of two oriented boxes, each grown by gap/2."""
    ha, hb = a.half + 0.5 * gap, b.half + 0.5 * gap
    t = b.centre - a.centre
    axes = [a.axes[:, i] for i in range(3)] + [b.axes[:, i] for i in range(3)]
    axes += [np.cross(a.axes[:, i], b.axes[:, j]) for i in range(3) for j in range(3)]
    for n in axes:
        ln = float(np.linalg.norm(n))
        if ln < 1e-12:
            continue
        n = n / ln
        ra = float(np.sum(ha * np.abs(a.axes.T @ n)))
        rb = float(np.sum(hb * np.abs(b.axes.T @ n)))
        if abs(float(t @ n)) > ra + rb:
            return False
    return True


# ---------------------------------------------------------------------------------------------
# distance to a wheel
# ---------------------------------------------------------------------------------------------
def _segment_distance(pts, a, b):
    ab = b - a
    t = np.clip(((pts - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(pts - (a + t[:, None] * ab), axis=1)


def polygon_distance(pts, poly) -> np.ndarray:
    """Signed distance of 2D points to a closed polygon (negative inside)."""
    poly = np.asarray(poly, dtype=float)
    d = np.full(len(pts), np.inf)
    inside = np.zeros(len(pts), dtype=bool)
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        d = np.minimum(d, _segment_distance(pts, a, b))
        crosses = (a[1] > pts[:, 1]) != (b[1] > pts[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[0] + (pts[:, 1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        inside ^= crosses & (pts[:, 0] < x)
    return np.where(inside, -d, d)


def wheel_polygons(p: PairParameters, j: int) -> List[np.ndarray]:
    """The profiles bounding wheel j with its shaft interface: body with hub, tooth ring."""
    return [S.profile(p, j), S.ring_profile(p, j)]


@functools.lru_cache(maxsize=8)
def _outline(p: PairParameters, j: int):
    """Wheel j's profiles (``wheel_polygons``), their (ρ, z) bounding rectangle (lower and
    upper corner) and the wheel's frame, once per design: the layout asks for them at every
    step of every chain."""
    polys = tuple(np.asarray(poly, dtype=float) for poly in wheel_polygons(p, j))
    lo = np.min([poly.min(axis=0) for poly in polys], axis=0)
    hi = np.max([poly.max(axis=0) for poly in polys], axis=0)
    return polys, lo, hi, S.wheel_frame(p, j)


def _halfplane(p: PairParameters, j: int, pts) -> np.ndarray:
    """(ρ, z) of assembly points in wheel j's axial half-planes."""
    origin, rot = _outline(p, j)[3]
    q = (np.asarray(pts, dtype=float) - origin) @ rot
    return np.stack([np.hypot(q[:, 0], q[:, 1]), q[:, 2]], axis=-1)


def wheel_distance(p: PairParameters, j: int, pts) -> np.ndarray:
    """Distance of assembly points to wheel j's envelope, exact for the solid of revolution
    of its profiles (negative inside): the distance in the point's axial half-plane."""
    hp = _halfplane(p, j, pts)
    return np.min([polygon_distance(hp, poly) for poly in _outline(p, j)[0]], axis=0)


# ---------------------------------------------------------------------------------------------
# the layout
# ---------------------------------------------------------------------------------------------
class Plate(NamedTuple):
    """A tombstone plate ⟂ shaft j in the wheel's frame: half width ``radius``, from local z0
    to z1 (z0 < z1), down to y = ``bottom``; and its holes (x, y, radius, z0, z1) in the
    same frame, y = 0 on the axis."""
    j: int
    role: str
    radius: float
    z0: float
    z1: float
    bottom: float
    holes: Tuple[Tuple[float, float, float, float, float], ...]


class Stand(NamedTuple):
    """Everything model.stand needs, in mm; frames: the wheels' own at driving angle 0."""
    height: float                           # H, axes above the base's top face
    base: Tuple[float, float, float, float]   # x0, x1, z0, z1 of the base (assembly frame)
    base_thickness: float
    base_holes: Tuple[Tuple[float, float, float], ...]   # (x, z, radius)
    plates: Tuple[Plate, ...]
    bearings: Dict[int, str]
    seats: Dict[int, Tuple[Tuple[float, float], ...]]    # j -> (z0, z1) of its bearing seats
    shaft_lengths: Dict[int, float]
    offsets: Dict[int, float]                            # how far each chain moved back
    keep_out: Tuple[Tuple[str, int, Box], ...]           # (kind, j, box) not in the stand


def bearing(p: PairParameters, j: int) -> Tuple[str, Tuple[float, float, float]]:
    """(preset, (d, D, B)) of shaft j's bearings, checked against the shaft."""
    key = p.value(f"{ROLES[j]}_bearing")
    d, D, B = BEARINGS[key]
    shaft_d = 2.0 * p.bore(j)
    if abs(d - shaft_d) > 1e-6:
        fits = [k for k, v in BEARINGS.items() if abs(v[0] - shaft_d) <= 1e-6]
        allowed = ", ".join(fits) if fits else "none of the presets: a shaft of 3, 4, 5, 6, " \
            "8, 10 or 12 mm (driving_bore/driven_bore)"
        raise DesignError(f"{ROLES[j]}_bearing", key, allowed,
                          f"its bore ({d:g} mm) must fit the {ROLES[j]} shaft "
                          f"({shaft_d:.6g} mm)")
    return key, (d, D, B)


def _frame_box(p, j, x, y, z) -> Box:
    """A box given by its ranges x, y, z in wheel j's frame."""
    origin, rot = S.wheel_frame(p, j)
    lo, hi = np.array([x[0], y[0], z[0]]), np.array([x[1], y[1], z[1]])
    return Box(origin + rot @ (0.5 * (lo + hi)), rot, 0.5 * (hi - lo))


def _pattern(count, circle, angle, diameter) -> List[Tuple[float, float, float]]:
    return [(0.5 * circle * math.cos(angle + 2 * math.pi * k / count),
             0.5 * circle * math.sin(angle + 2 * math.pi * k / count), 0.5 * diameter)
            for k in range(int(count))]


def _chain(p: PairParameters, j: int, offset: float, H: float):
    """(plates, rotating boxes, static boxes, seats, shaft length) of shaft j's chain moved
    back by ``offset``."""
    role = ROLES[j]
    c = p.value("print_clearance")
    gap = p.value("stand_clearance")
    wall = p.value("stand_wall")
    T = p.value("base_thickness")
    _key, (d, D, B) = bearing(p, j)
    s = p.shaft(j)
    back = min(s.hub_end, s.z_lo)                   # the wheel's last point along −z
    R_b = 0.5 * D + wall
    width = B + LIP
    span = max(2.0 * D, 20.0)
    lip_r = 0.25 * (d + D) + c
    seat_r = 0.5 * D + c
    bottom = -H - T
    z1 = back - gap - offset                         # block 1's face towards the wheel
    b1 = (z1 - width, z1)
    b2 = (b1[1] - span - width, b1[1] - span)
    seats = ((z1 - B, z1), (b2[0], b2[0] + B))
    plates = [Plate(j, f"{role} bearing 1", R_b, b1[0], b1[1], bottom,
                    ((0.0, 0.0, seat_r, z1 - B, z1), (0.0, 0.0, lip_r, b1[0], z1 - B))),
              Plate(j, f"{role} bearing 2", R_b, b2[0], b2[1], bottom,
                    ((0.0, 0.0, seat_r, b2[0], b2[0] + B), (0.0, 0.0, lip_r, b2[0] + B, b2[1])))]
    cl, cd = p.value("coupling_length"), p.value("coupling_diameter")
    cz1 = b2[0] - gap
    cz0 = cz1 - cl
    unit = "motor" if j == 1 else "encoder"
    pm1 = cz0 - gap
    pm0 = pm1 - wall
    holes = _pattern(p.value(f"{unit}_hole_count"), p.value(f"{unit}_hole_circle"),
                     p.value(f"{unit}_hole_angle"), p.value(f"{unit}_hole_diameter") + 2 * c)
    pilot = 0.5 * p.value(f"{unit}_pilot_diameter") + c
    reach = max([pilot] + [math.hypot(x, y) + r for x, y, r in holes])
    size = p.value(f"{unit}_size")
    R_m = max(reach + wall, 0.5 * size)
    plates.append(Plate(j, f"{unit} plate", R_m, pm0, pm1, bottom,
                        tuple([(0.0, 0.0, pilot, pm0, pm1)] +
                              [(x, y, r, pm0, pm1) for x, y, r in holes])))
    rotating = [("coupling", _frame_box(p, j, (-0.5 * cd, 0.5 * cd), (-0.5 * cd, 0.5 * cd),
                                        (cz0, cz1))),
                ("shaft", _frame_box(p, j, (-0.5 * d, 0.5 * d), (-0.5 * d, 0.5 * d),
                                     (cz0, back)))]
    static = [(unit, _frame_box(p, j, (-0.5 * size, 0.5 * size), (-0.5 * size, 0.5 * size),
                                (pm0 - size, pm0)))]
    end = s.bore_top if s.bore > 0 else back
    shaft_length = end - 0.5 * (cz0 + cz1)
    return plates, rotating, static, seats, shaft_length


def plate_box(p: PairParameters, plate: Plate) -> Box:
    return _frame_box(p, plate.j, (-plate.radius, plate.radius), (plate.bottom, plate.radius),
                      (plate.z0, plate.z1))


def _clear_of_wheel(p, box: Box, k: int, gap: float) -> bool:
    pts, pad = box.surface_points()
    # the distance to the (ρ, z) rectangle around the profiles bounds the distance to them
    # from below: only the points nearer than the clearance to it are measured
    _polys, lo, hi, _frame = _outline(p, k)
    hp = _halfplane(p, k, pts)
    out = np.hypot(np.maximum(0.0, np.maximum(lo[0] - hp[:, 0], hp[:, 0] - hi[0])),
                   np.maximum(0.0, np.maximum(lo[1] - hp[:, 1], hp[:, 1] - hi[1])))
    near = out < gap + pad
    return not near.any() or bool(wheel_distance(p, k, pts[near]).min() >= gap + pad)


def _named(p, chain, j):
    """(static, rotating) boxes of a chain with their names."""
    plates, rotating, static, _s, _l = chain
    role = ROLES[j]
    fixed = [(pl.role, plate_box(p, pl)) for pl in plates] + [(n, b) for n, b in static]
    turning = [(f"{role} {n}", b) for n, b in rotating]
    return fixed, turning


def _conflicts(p, chains, gap) -> Dict[int, Tuple[str, str]]:
    """{chain to move back: (the part that must move, why)}: a part of chain j against wheel
    k; a static part of one chain (a plate, the motor or encoder body) against a turning part
    of the other (its owner moves); the two chains' turning parts, or a motor or encoder body
    against the other chain's parts (the driven chain moves)."""
    move = {}
    named = {j: _named(p, chains[j], j) for j in (1, 2)}
    for j in (1, 2):
        fixed, turning = named[j]
        for name, box in fixed + turning:
            if not _clear_of_wheel(p, box, 3 - j, gap):
                move.setdefault(j, (name, f"the {name} meets the {ROLES[3 - j]} wheel"))
    (f1, t1), (f2, t2) = named[1], named[2]
    bodies = ("motor", "encoder")
    # (chain that moves, its part, the other part)
    checks = [(1, a, b) for a in f1 for b in t2] + [(2, a, b) for a in f2 for b in t1] + \
        [(2, a, b) for a in t2 for b in t1] + \
        [(2, a, b) for a in f2 for b in f1 if a[0] in bodies] + \
        [(1, b, a) for a in f2 for b in f1 if b[0] in bodies and a[0] not in bodies]
    for j, (na, a), (nb, b) in checks:
        if j not in move and boxes_overlap(a, b, gap):
            move[j] = (na, f"the {na} meets the {nb}")
    return move


def _input_of(part: str, j: int) -> str:
    """The stand input that sizes a part named ``part`` of chain j."""
    for word, key in (("motor", "motor_size"), ("encoder", "encoder_size"),
                      ("coupling", "coupling_diameter"), ("bearing", f"{ROLES[j]}_bearing"),
                      ("shaft", f"{ROLES[j]}_bore")):
        if word in part:
            return key
    return "stand_clearance"


def layout(p: PairParameters) -> Stand:
    """The stand of the pair ``p`` (DesignError naming the stand input that cannot be met)."""
    H = p.value("axis_height")
    gap = p.value("stand_clearance")
    T = p.value("base_thickness")
    for j in (1, 2):
        if p.bore(j) <= 0:
            raise DesignError(f"{ROLES[j]}_bore", 0.0, "> 0 mm (a shaft)",
                              "the stand holds the wheels on shafts")
        bearing(p, j)
    offsets = {1: 0.0, 2: 0.0}
    while True:
        chains = {j: _chain(p, j, offsets[j], H) for j in (1, 2)}
        move = _conflicts(p, chains, gap)
        if not move:
            break
        for j, (part, why) in move.items():
            offsets[j] += PUSH_STEP
            if offsets[j] > PUSH_MAX:
                key = _input_of(part, j)
                unit = "motor" if j == 1 else "encoder"
                raise DesignError(f"stand.{key}" if key != f"{ROLES[j]}_bore" else key,
                                  p.value(key), "a size whose stand clears the pair",
                                  f"{why} (stand clearance {gap:g} mm) however far back the "
                                  f"{ROLES[j]} bearings, coupling and {unit} go (up to "
                                  f"{PUSH_MAX:g} mm)")
    # the base: under every plate and clear of the wheels, couplings, motor and encoder
    reach = max(S.envelope_radius(p, j) for j in (1, 2))
    need = max(reach, 0.5 * p.value("motor_size"), 0.5 * p.value("encoder_size"),
               0.5 * p.value("coupling_diameter")) + gap
    if H < need:
        raise DesignError("axis_height", H, f"≥ {need:.6g} mm", "the base must clear the "
                          "wheels, couplings, motor and encoder by the stand clearance")
    plates = tuple(pl for j in (1, 2) for pl in chains[j][0])
    corners = []
    for pl in plates:
        origin, rot = S.wheel_frame(p, pl.j)
        for x in (-pl.radius, pl.radius):
            for z in (pl.z0, pl.z1):
                q = origin + rot @ np.array([x, 0.0, z])
                corners.append((q[0], q[2]))
    corners = np.array(corners)
    screw = 0.5 * p.value("base_screw_diameter") + p.value("print_clearance")
    margin = 2.0 * screw + p.value("stand_wall")
    x0, z0 = corners.min(axis=0) - margin
    x1, z1 = corners.max(axis=0) + margin
    holes = tuple((x, z, screw) for x in (x0 + 0.5 * margin, x1 - 0.5 * margin)
                  for z in (z0 + 0.5 * margin, z1 - 0.5 * margin))
    keep = tuple((name, j, b) for j in (1, 2) for name, b in chains[j][1] + chains[j][2])
    return Stand(H, (float(x0), float(x1), float(z0), float(z1)), T, holes, plates,
                 {j: p.value(f"{ROLES[j]}_bearing") for j in (1, 2)},
                 {j: chains[j][3] for j in (1, 2)},
                 {j: float(chains[j][4]) for j in (1, 2)}, dict(offsets), keep)


def axis_of(p: PairParameters, j: int) -> Tuple[np.ndarray, np.ndarray]:
    """(origin, unit direction) of shaft j's axis in the assembly frame (the wheel's)."""
    origin, rot = S.wheel_frame(p, j)
    return origin, rot[:, 2]


def base_box(stand: Stand) -> Box:
    x0, x1, z0, z1 = stand.base
    y1, y0 = -stand.height, -stand.height - stand.base_thickness
    lo, hi = np.array([x0, y0, z0]), np.array([x1, y1, z1])
    return Box(0.5 * (lo + hi), np.eye(3), 0.5 * (hi - lo))
