"""The test stand of a pair (issue 16): its solid and its document object (FreeCAD App only).

- ``build_stand(params)`` -> Part.Solid: the printable frame of ``core.stand.layout`` in the
  assembly frame (line-gear-math.md §4): a base plate at y = −H, the bearing blocks, the motor
  plate on the driving shaft and the encoder plate on the driven shaft, fused into one solid,
  then every hole cut at once (bearing seats, their lips, pilot and screw holes, the base's
  screw holes).
- ``LineGearStand`` (Part::FeaturePython, ``Proxy.Type == "LineGearStand"``): made from a pair
  by ``make_stand(doc, pair)``; its inputs are the pair's ``Stand`` properties (the design's
  ``[stand]`` section).  It rebuilds when the pair's parameters change (a JSON signature of
  them in the hidden ``BuiltFrom``) and follows the pair's ``Placement``.
- ``measure(params, stand, wheels)``: what the tests and the exporter check on the solids —
  the least distance from the stand to each wheel over a full turn, the seats' axes against
  the pair's axes, validity.
"""
from __future__ import annotations

import json
import math
from typing import Dict, Optional

import numpy as np

import FreeCAD
import Part

from ..core import shaft as S
from ..core import stand as ST
from ..core.params import DesignError

V = FreeCAD.Vector
STAND_TYPE = "LineGearStand"
PROBLEM = "Problem"       # the stand's read-only message property (see execute)
HOLE_EXTRA = 1.0          # mm: holes reach this far beyond the faces they open on


def _frame_matrix(params, j) -> FreeCAD.Matrix:
    origin, rot = S.wheel_frame(params, j)
    return FreeCAD.Matrix(*(list(rot[0]) + [origin[0]] + list(rot[1]) + [origin[1]]
                            + list(rot[2]) + [origin[2]] + [0.0, 0.0, 0.0, 1.0]))


def _placed(shape, params, j):
    """``shape`` drawn in wheel j's frame, moved into the assembly frame (geometry moved)."""
    shape.transformShape(_frame_matrix(params, j), True)
    return shape


def _plate_solid(params, plate: ST.Plate):
    """The tombstone: |x| ≤ R from the base's bottom up to the axis, a half disc of radius R
    over it, extruded along the shaft from z0 to z1 (wheel frame)."""
    r, z = plate.radius, plate.z0
    a, b = V(-r, plate.bottom, z), V(r, plate.bottom, z)
    c, d = V(r, 0.0, z), V(-r, 0.0, z)
    arc = Part.Arc(c, V(0.0, r, z), d)
    wire = Part.Wire([Part.LineSegment(a, b).toShape(), Part.LineSegment(b, c).toShape(),
                      arc.toShape(), Part.LineSegment(d, a).toShape()])
    return _placed(Part.Face(wire).extrude(V(0.0, 0.0, plate.z1 - plate.z0)), params, plate.j)


def _hole_solids(params, plate: ST.Plate):
    """The plate's holes as cylinders along the shaft; an end on a face of the plate reaches
    beyond it, an end inside (a bearing seat's bottom) stays."""
    out = []
    blind = [h for h in plate.holes if h[3] > plate.z0 + 1e-9 or h[4] < plate.z1 - 1e-9]
    widest = max((h[2] for h in blind), default=0.0)          # a bearing seat
    for x, y, r, z0, z1 in plate.holes:
        lo = z0 - HOLE_EXTRA if abs(z0 - plate.z0) <= 1e-9 else z0
        hi = z1 + HOLE_EXTRA if abs(z1 - plate.z1) <= 1e-9 else z1
        if r < widest:                       # a lip's hole reaches into its seat
            lo, hi = (lo, hi + 0.5 * (plate.z1 - plate.z0)) if abs(z0 - plate.z0) <= 1e-9 \
                else (lo - 0.5 * (plate.z1 - plate.z0), hi)
        out.append(_placed(Part.makeCylinder(r, hi - lo, V(x, y, lo), V(0, 0, 1)),
                           params, plate.j))
    return out


def build_stand(params, stand: Optional[ST.Stand] = None) -> Part.Shape:
    """The stand's one solid in the assembly frame (DesignError: core.stand.layout's)."""
    stand = stand or ST.layout(params)
    x0, x1, z0, z1 = stand.base
    y0 = -stand.height - stand.base_thickness
    base = Part.makeBox(x1 - x0, stand.base_thickness, z1 - z0, V(x0, y0, z0))
    plates = [_plate_solid(params, pl) for pl in stand.plates]
    frame = base.fuse(plates).removeSplitter()
    holes = [h for pl in stand.plates for h in _hole_solids(params, pl)]
    holes += [Part.makeCylinder(r, stand.base_thickness + 2 * HOLE_EXTRA,
                                V(x, y0 - HOLE_EXTRA, z), V(0, 1, 0))
              for x, z, r in stand.base_holes]
    solid = frame.cut(holes)
    solids = solid.Solids
    if len(solids) != 1:
        raise RuntimeError(f"stand: {len(solids)} solids after the fuse and the holes")
    out = solids[0]
    if not out.isValid():
        out.fix(1e-7, 1e-7, 1e-7)
    if not out.isValid():
        raise RuntimeError("stand: the solid is not valid")
    return out


# ---------------------------------------------------------------------------------------------
# measurements on the solids (tests, export report)
# ---------------------------------------------------------------------------------------------
def seat_axes(shape, radius, tol=1e-6):
    """(centre, direction) of every cylindrical face of ``radius`` (the bearing seats)."""
    out = []
    for f in shape.Faces:
        s = f.Surface
        if isinstance(s, Part.Cylinder) and abs(s.Radius - radius) <= tol:
            out.append((np.array([s.Center.x, s.Center.y, s.Center.z]),
                        np.array([s.Axis.x, s.Axis.y, s.Axis.z])))
    return out


def line_deviation(point, direction, origin, axis) -> float:
    """Largest distance of the line (point, direction) from the line (origin, axis) over a
    metre along it around ``point`` (1 m lever: an angle shows in mm)."""
    axis = axis / np.linalg.norm(axis)
    direction = direction / np.linalg.norm(direction)
    worst = 0.0
    for s in (-500.0, 0.0, 500.0):
        q = point + s * direction - origin
        worst = max(worst, float(np.linalg.norm(q - (q @ axis) * axis)))
    return worst


def _boxes(faces) -> np.ndarray:
    """(faces, 2, 3): the lower and upper corners of the faces' bounding boxes."""
    out = np.empty((len(faces), 2, 3))
    for m, f in enumerate(faces):
        bb = f.BoundBox
        out[m] = ((bb.XMin, bb.YMin, bb.ZMin), (bb.XMax, bb.YMax, bb.ZMax))
    return out


PIECES = 4      # a B-spline face's poles in up to PIECES × PIECES blocks, a box each


def _pole_blocks(poles, du: int, dv: int) -> np.ndarray:
    """(blocks, 2, 3): boxes of overlapping blocks of a B-spline surface's poles (nu, nv, 3)
    that together hold the surface: the span m of a direction of degree p depends on poles
    m − p … m only, and lies in their convex hull (positive weights), so blocks of up to
    PIECES consecutive spans, with the p poles before them, cover it."""
    def groups(n, p):
        k = max(1, math.ceil((n - p) / PIECES))
        return [(m0 - p, min(m0 + k, n)) for m0 in range(p, n, k)]
    out = []
    for a, b in groups(poles.shape[0], du):
        for c, d in groups(poles.shape[1], dv):
            block = poles[a:b, c:d].reshape(-1, 3)
            out.append((block.min(axis=0), block.max(axis=0)))
    return np.array(out).reshape(-1, 2, 3)


def pole_arrays(faces):
    """Per face, (poles (nu, nv, 3), u degree, v degree) of a non-periodic B-spline face, or
    None: read once for a shape measured at many rotations (``least_distance``'s
    ``b_poles``)."""
    out = []
    for f in faces:
        surf = f.Surface
        if isinstance(surf, Part.BSplineSurface) and not (surf.isUPeriodic()
                                                          or surf.isVPeriodic()):
            poles = np.array([[(q.x, q.y, q.z) for q in row] for row in surf.getPoles()])
            out.append((poles, surf.UDegree, surf.VDegree))
        else:
            out.append(None)
    return out


def _pieces(faces, poles=None):
    """(face index of each piece, (pieces, 2, 3) boxes): one box per face, or for a B-spline
    face its pole blocks' boxes cut to the face's own (a helical flank's one box reaches the
    stand's seats and plates, its blocks keep their distance).  Pieces of a face are
    consecutive.  ``poles``: ``pole_arrays`` of these faces, if known."""
    owner, boxes = [], []
    whole = _boxes(faces)
    poles = pole_arrays(faces) if poles is None else poles
    for m, entry in enumerate(poles):
        sub = None
        if entry is not None:
            sub = _pole_blocks(*entry)
            sub = np.stack([np.maximum(sub[:, 0], whole[m, 0]),
                            np.minimum(sub[:, 1], whole[m, 1])], axis=1)
            sub = sub[(sub[:, 0] <= sub[:, 1]).all(axis=1)]
        if sub is None or not len(sub):
            sub = whole[m:m + 1]
        owner += [m] * len(sub)
        boxes.append(sub)
    return np.array(owner, dtype=int), np.concatenate(boxes)


def _unit(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float) / v.Length


def _surfaces(faces):
    """(planes, cylinders) among the faces: (indices, a point of each plane (rows), its unit
    normal) and (indices, a point of each axis, its unit direction, radius)."""
    planes, cylinders = [], []
    for m, f in enumerate(faces):
        s = f.Surface
        if isinstance(s, Part.Plane):
            planes.append((m, tuple(s.Position), _unit(s.Axis)))
        elif isinstance(s, Part.Cylinder):
            cylinders.append((m, tuple(s.Center), _unit(s.Axis), s.Radius))

    def col(rows, c, width=3):
        return np.array([r[c] for r in rows], dtype=float).reshape(-1, width)
    return ((np.array([r[0] for r in planes], dtype=int), col(planes, 1), col(planes, 2)),
            (np.array([r[0] for r in cylinders], dtype=int), col(cylinders, 1),
             col(cylinders, 2), col(cylinders, 3, 1)[:, 0]))


_CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])


def _corners(boxes) -> np.ndarray:
    """(boxes, 8, 3): the corners of (boxes, 2, 3) lower/upper corner pairs."""
    return np.where(_CORNERS[None, :, :] == 0, boxes[:, None, 0, :], boxes[:, None, 1, :])


def _plane_gaps(planes, boxes) -> np.ndarray:
    """(planar faces, boxes): the distance from each planar face's whole plane to each box
    (0 where the plane cuts it) — a lower bound of the distance from the face, which lies in
    its plane, to what the box holds."""
    idx, p0, n = planes
    corners = _corners(boxes)
    d = np.einsum("bcx,px->pbc", corners, n) - np.einsum("px,px->p", p0, n)[:, None, None]
    one_side = (d > 0).all(axis=2) | (d < 0).all(axis=2)
    return np.where(one_side, np.abs(d).min(axis=2), 0.0)


def _cylinder_gaps(cylinders, boxes, iterations=60) -> np.ndarray:
    """(cylindrical faces, boxes): a lower bound of the distance from each cylindrical face to
    what each box holds.  The face lies at radius R from its axis and every point of the box
    between the box's least and largest distance from that axis (the least by a golden
    section along the axis over the box's span: the distance from a point of a line to a box
    is convex along it; the largest at a corner), so the radial difference bounds the
    distance.  0 where R lies within that range."""
    idx, c, u, R = cylinders
    corners = _corners(boxes)
    rel = corners[None, :, :, :] - c[:, None, None, :]           # (cyl, boxes, 8, 3)
    along = np.einsum("qbcx,qx->qbc", rel, u)
    radial = rel - along[..., None] * u[:, None, None, :]
    r_max = np.sqrt(np.einsum("qbcx,qbcx->qbc", radial, radial)).max(axis=2)

    def to_box(t):                     # distance from the axis point at t to each box
        p = c[:, None, :] + t[..., None] * u[:, None, :]         # (cyl, boxes, 3)
        out = np.maximum(0.0, np.maximum(boxes[None, :, 0, :] - p, p - boxes[None, :, 1, :]))
        return np.sqrt(np.einsum("qbx,qbx->qb", out, out))
    lo, hi = along.min(axis=2), along.max(axis=2)
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = to_box(x1), to_box(x2)
    for _ in range(iterations):
        left = f1 <= f2                # the minimum lies in [lo, x2], else in [x1, hi]
        hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
        new = np.where(left, hi - g * (hi - lo), lo + g * (hi - lo))
        f_new = to_box(new)
        x1, x2 = np.where(left, new, x2), np.where(left, x1, new)
        f1, f2 = np.where(left, f_new, f2), np.where(left, f1, f_new)
    # the distance changes by at most the step along the (unit) axis: over the last bracket
    # it is nowhere below its value at an end less the bracket's width
    r_min = np.maximum(0.0, np.maximum(to_box(lo), to_box(hi)) - (hi - lo))
    Rq = R[:, None]
    return np.maximum(0.0, np.maximum(r_min - Rq, Rq - r_max))


def _surface_bounds(faces, owner, boxes) -> np.ndarray:
    """(pieces of the faces, boxes): the plane and cylinder bounds of each piece's face
    against each box (0 for a face of any other kind); ``owner``: each piece's face."""
    out = np.zeros((len(owner), len(boxes)))
    for (idx, *rest), bounds in zip(_surfaces(faces), (_plane_gaps, _cylinder_gaps)):
        if not len(idx):
            continue
        row = np.searchsorted(idx, owner)                  # the piece's face among idx
        has = (row < len(idx)) & (idx[np.minimum(row, len(idx) - 1)] == owner)
        out[has] = bounds((idx, *rest), boxes)[row[has]]
    return out


def least_distance(a, b, b_poles=None) -> float:
    """Least distance between two shapes, face pair by face pair in the order of a lower
    bound of their distance, skipping pairs whose bound is beyond the best found
    (BRepExtrema on whole wheels takes tens of seconds; this, a fraction of one).  The bound:
    the distance between the faces' bounding boxes (a B-spline face's: the boxes of blocks of
    its poles, ``_pieces``), where a face is planar the distance from its plane to the other
    face's boxes, and where it is cylindrical the difference of its radius from the boxes'
    distances to its axis (the stand's plates and seats face the wheels across gaps one
    box does not see, and OCC 7.8 takes 0.1–0.4 s a pair of faces).  ``b_poles``: the
    ``pole_arrays`` of b's faces where already known."""
    fa, fb = a.Faces, b.Faces
    (oa, ba), (ob, bb) = _pieces(fa), _pieces(fb, b_poles)
    gap = np.sqrt(np.sum(np.maximum(0.0, np.maximum(ba[:, None, 0] - bb[None, :, 1],
                                                    bb[None, :, 0] - ba[:, None, 1])) ** 2,
                         axis=-1))                             # (pieces of a, pieces of b)
    gap = np.maximum(gap, _surface_bounds(fa, oa, bb))
    gap = np.maximum(gap, _surface_bounds(fb, ob, ba).T)
    # a face pair's bound: the least over its pieces' pairs
    starts_a = np.r_[0, np.nonzero(np.diff(oa))[0] + 1]
    starts_b = np.r_[0, np.nonzero(np.diff(ob))[0] + 1]
    gap = np.minimum.reduceat(np.minimum.reduceat(gap, starts_a, axis=0), starts_b, axis=1)
    order = np.argsort(gap, axis=None, kind="stable")
    best = math.inf
    for flat in order:
        i, k = divmod(int(flat), len(fb))
        if gap[i, k] >= best:
            break
        best = min(best, fa[i].distToShape(fb[k])[0])
    return float(best)


def _turn(axis, angle) -> np.ndarray:
    """Rotation matrix about the unit ``axis`` by ``angle`` (Rodrigues)."""
    u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def measure(params, stand_solid, wheels, angles=12, stand=None) -> Dict[str, object]:
    """The stand against the pair, on the solids (all in the assembly frame): least distance
    from the stand to each wheel with the wheel turned about its axis through ``angles``
    positions of a full turn (distToShape; negative: they intersect, by the common volume),
    the deviation of the bearing seats' axes from the pair's axes, validity."""
    stand = stand or ST.layout(params)
    out = {"valid": bool(stand_solid.isValid()), "solids": len(stand_solid.Solids),
           "volume_mm3": float(stand_solid.Volume), "wheels": {}, "axes": {}}
    for (name, j), wheel in zip(((k, v) for v, k in ST.ROLES.items()), wheels):
        origin, axis = ST.axis_of(params, j)
        least = math.inf
        # the wheel's poles read once, turned with it (the turned copy's faces keep their order)
        poles = pole_arrays(wheel.Faces)
        for k in range(angles):
            w = wheel.copy()
            w.rotate(V(*origin), V(*axis), 360.0 * k / angles)
            rot = _turn(axis, 2.0 * math.pi * k / angles)
            turned = [None if e is None else ((e[0] - origin) @ rot.T + origin, e[1], e[2])
                      for e in poles]
            d = least_distance(stand_solid, w, turned)
            if d <= 1e-9:
                common = stand_solid.common(w).Volume
                d = -common if common > 1e-9 else 0.0
            least = min(least, float(d))
        out["wheels"][name] = {"least_distance_mm": least, "angles": angles}
        _key, (_d, D, _B) = ST.bearing(params, j)
        seats = seat_axes(stand_solid, 0.5 * D + params.value("print_clearance"))
        dev = [line_deviation(c, a, origin, axis) for c, a in seats]
        out["axes"][name] = {"seats": len(seats), "max_deviation_mm": max(dev) if dev else None}
    out["shaft_lengths_mm"] = {ST.ROLES[j]: v for j, v in stand.shaft_lengths.items()}
    out["bearings"] = {ST.ROLES[j]: v for j, v in stand.bearings.items()}
    out["axis_height_mm"] = stand.height
    return out


# ---------------------------------------------------------------------------------------------
# the document object
# ---------------------------------------------------------------------------------------------
class LineGearStand:
    """Proxy of the stand: JSON state only (see model.features)."""
    Type = STAND_TYPE

    def __init__(self, obj, pair):
        self.Type = STAND_TYPE
        obj.Proxy = self
        obj.addProperty("App::PropertyLink", "Pair", "LineGear", "the line-gear pair")
        obj.addProperty("App::PropertyString", "BuiltFrom", "LineGear",
                        "parameters of the current solid (JSON)")
        for name, doc in (("DrivingShaftLength", "driving shaft: from the end of its bore in "
                           "the wheel to the middle of the coupling"),
                          ("DrivenShaftLength", "driven shaft: from the end of its bore in "
                           "the wheel to the middle of the coupling"),
                          ("AxisHeightUsed", "height of the axes above the base")):
            obj.addProperty("App::PropertyLength", name, "Stand", doc)
            obj.setEditorMode(name, 1)
        obj.setEditorMode("BuiltFrom", 2)
        obj.setEditorMode("Placement", 1)          # follows the pair: move the pair instead
        _add_problem(obj)
        obj.Pair = pair

    def __getstate__(self):
        return {"Type": self.Type}

    def __setstate__(self, state):
        self.Type = (state or {}).get("Type", STAND_TYPE)

    def dumps(self):
        return self.__getstate__()

    def loads(self, state):
        self.__setstate__(state)

    def onDocumentRestored(self, obj):
        from . import restore
        from .features import _attach_views, pair_parameters
        restore.document_restored(obj, pair_parameters)
        _add_problem(obj)
        if obj.Pair is not None:
            _attach_views(obj.Pair)

    def execute(self, obj):
        # like the pair's children (model.features): a design the stand cannot be built from
        # is one console line and the stand's Problem property, never an exception; the last
        # valid solid stays
        from .features import pair_parameters, pair_placement, pair_problem
        if obj.Pair is None:
            FreeCAD.Console.PrintError(f"LineGear: {obj.Label}: no pair (Pair is empty)\n")
            return
        if pair_problem(obj.Pair):
            return                  # the pair reports it
        try:
            p = pair_parameters(obj.Pair)
            sig = json.dumps(p.to_design(resolved=True), sort_keys=True)
            if sig != obj.BuiltFrom or obj.Shape.isNull():
                stand = ST.layout(p)
                obj.Shape = build_stand(p, stand)
                obj.BuiltFrom = sig
                obj.DrivingShaftLength = stand.shaft_lengths[1]
                obj.DrivenShaftLength = stand.shaft_lengths[2]
                obj.AxisHeightUsed = stand.height
        except DesignError as e:
            FreeCAD.Console.PrintError(f"LineGear: {obj.Label}: {e}\n")
            if getattr(obj, PROBLEM) != str(e):
                setattr(obj, PROBLEM, str(e))
            return
        if getattr(obj, PROBLEM) != "":
            setattr(obj, PROBLEM, "")
        obj.Placement = pair_placement(obj.Pair)


def _add_problem(obj):
    if PROBLEM not in obj.PropertiesList:
        obj.addProperty("App::PropertyString", PROBLEM, "LineGear", "why the stand cannot "
                        "be built from the pair's design (empty: it was built)")
        obj.setEditorMode(PROBLEM, 1)


def make_stand(doc, pair, name="LineGearStand", recompute=True):
    """A LineGearStand for ``pair`` in ``doc`` (its view provider too with the GUI up)."""
    from .features import _attach_views, is_pair, pair_parameters
    if not is_pair(pair):
        raise DesignError("pair", getattr(pair, "Name", pair), "a LineGearPair object",
                          "a stand is made from a pair")
    ST.layout(pair_parameters(pair))               # refuse before touching the document
    obj = doc.addObject("Part::FeaturePython", name)
    LineGearStand(obj, pair)
    obj.Label = f"{pair.Label} stand"
    _attach_views(pair)
    if recompute:
        doc.recompute()
    return obj


def stands(pair) -> list:
    """The LineGearStand objects made from ``pair``."""
    return [o for o in pair.InList if getattr(getattr(o, "Proxy", None), "Type", None)
            == STAND_TYPE and getattr(o, "Pair", None) == pair]
