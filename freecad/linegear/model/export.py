"""Export a line-gear pair to manufacturing files, with a report (FreeCAD App layer only).

``export_pair(params_or_pair, out_dir)`` writes, for one pair placed in the assembly frame of
``docs/math.md`` §4 (driving axis +Z through the origin, driven axis u2 through O2):

    driving.step  driven.step  assembly.step    STEP (AP214), one solid each / both, named
    driving.stl   driven.stl                    binary STL, checked watertight
    driving.brep  driven.brep                   OpenCASCADE BREP
    pair.FCStd                                  parametric document (LineGearPair object)
    print.3mf     assembly.3mf                  3MF (on request): the wheels laid flat on the
                                                build plate side by side; in assembly position
    sliding.csv   sliding.png                   σ1, σ2 against t (Eq. 26)
    report.json                                 inputs, derived quantities, axes, volumes,
                                                checks and the file list (REPORT_SCHEMA)

The solids come from the model API (``build_pair_shapes``; the .FCStd from ``make_pair``):
this module never builds geometry of its own.  Each format is one small writer in
``WRITERS``; the files go into a staging folder that replaces ``out_dir`` as a whole only when
complete and checked (``outfolder``).  STL meshes follow each wheel's size by default and are
refused, before any long meshing, when they would exceed ``STL_FACET_BUDGET`` facets.
"""
from __future__ import annotations

import datetime
import hashlib
import math
import os
import shutil
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, Optional, Sequence

import numpy as np

import FreeCAD
import Part

from ..core import sliding as sl
from ..core.design import load_design
from ..core.params import DEG, DERIVED, DesignError, PairParameters, derived_quantities, \
    design_schema, from_design
from . import outfolder

FORMATS = ("step", "stl", "brep", "fcstd", "3mf")
DEFAULT_FORMATS = ("step", "stl", "brep", "fcstd")      # 3mf on request (--formats)
# STL chordal (linear) deflection by default: this fraction of each wheel's bounding-box
# diagonal, so a part 100× larger gets the same facets; every example (wheel diagonals
# 22–119 mm) is then meshed at 0.0017–0.0096 mm, at least as fine as the former fixed 0.01 mm
DEFAULT_STL_RELATIVE_DEFLECTION = 8e-5
STL_ANGULAR_DEFLECTION = 0.25      # rad, angular deflection between neighbouring facets
STL_FACET_BUDGET = 2_000_000       # facets per wheel (a 100 MB binary STL): refused above
STL_PROBE_RELATIVE = 5e-4          # × diagonal: the coarse mesh that estimates the facets
REPORT_SCHEMA_ID = "linegear-export-report"
REPORT_SCHEMA_VERSION = 1
WHEELS = (("driving", 1), ("driven", 2))


class ExportError(RuntimeError):
    """The export of a valid design failed (a broken solid, a leaking mesh, an I/O error)."""


# ---------------------------------------------------------------------------------------------
# Model API (written in freecad/linegear/model/ by the model layer): looked up lazily so this
# module imports even before a document object exists.
# ---------------------------------------------------------------------------------------------
def _model():
    from .. import model
    return model


def build_pair_shapes(params: PairParameters, phi: float = 0.0, progress=None):
    """(driving, driven) placed solids, wheel by wheel (``progress`` hears which).  A wheel
    the model cannot build raises ExportError with the model's reason."""
    say = progress or (lambda stage: None)
    out = []
    for name, j in WHEELS:
        say(f"solids: {name} wheel")
        try:
            solid = _model().build_wheel(params, j)
        except (RuntimeError, Part.OCCError) as e:
            raise ExportError(f"{params.name}: the {name} wheel could not be built: {e}")
        solid.Placement = wheel_placement(params, j, phi)
        out.append(solid)
    return tuple(out)


def wheel_placement(params: PairParameters, j: int, phi: float = 0.0):
    return _model().wheel_placement(params, j, phi)


def make_pair(doc, design, recompute=True):
    return _model().make_pair(doc, design, recompute=recompute)


# ---------------------------------------------------------------------------------------------
def resolve_params(params_or_pair) -> tuple:
    """(PairParameters, meshing angle φ [rad], source path or None) from a PairParameters, a
    design dictionary, a design-file path or a LineGearPair document object."""
    if isinstance(params_or_pair, PairParameters):
        return params_or_pair, 0.0, None
    if isinstance(params_or_pair, dict):
        return from_design(params_or_pair), 0.0, None
    if isinstance(params_or_pair, (str, os.PathLike)):
        path = os.fspath(params_or_pair)
        return load_design(path), 0.0, os.path.abspath(path)
    obj = params_or_pair
    model = _model()
    if model.is_pair(obj):                                   # a LineGearPair document object
        return model.pair_parameters(obj), model.meshing_angle(obj), None
    raise DesignError("design", type(params_or_pair).__name__,
                      "PairParameters, a design dict, a design file or a LineGearPair object",
                      "cannot export this kind of object")


def _vec(v) -> list:
    return [float(v.x), float(v.y), float(v.z)]


def wheel_axis(params: PairParameters, j: int, phi: float = 0.0) -> Dict[str, list]:
    """The axis of wheel j in the assembly frame: origin and unit direction (the local +z of the
    wheel's curve frame, from the model's placement)."""
    pl = wheel_placement(params, j, phi)
    d = pl.Rotation.multVec(FreeCAD.Vector(0, 0, 1))
    d.normalize()
    return {"origin": _vec(pl.Base), "direction": _vec(d)}


def _check_solid(shape, label: str):
    if shape is None or shape.isNull():
        raise ExportError(f"{label}: the model returned no shape")
    if len(shape.Solids) != 1:
        raise ExportError(f"{label}: expected one solid, the shape has {len(shape.Solids)}")
    if not shape.isValid():
        raise ExportError(f"{label}: the solid is not valid (BRepCheck failed)")
    if not shape.Volume > 0:
        raise ExportError(f"{label}: the solid has volume {shape.Volume:.6g} mm³")


WELD_TOLERANCE = 1e-7   # mm: mesh points closer than this are one point (far below float32)


def weld_points(mesh, tol: float = WELD_TOLERANCE):
    """(mesh, merged): the mesh with points closer than ``tol`` merged into one and −0.0
    written as 0.0, so that facets meeting at a B-rep edge share exactly the same corner
    coordinates in the STL file; facets that collapse are dropped."""
    import Mesh
    from scipy.spatial import cKDTree
    points, facets = mesh.Topology
    pts = np.array([[p.x, p.y, p.z] for p in points], dtype=float) + 0.0
    f = np.asarray(facets, dtype=np.int64).reshape(-1, 3)
    parent = np.arange(len(pts))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    pairs = cKDTree(pts).query_pairs(tol, output_type="ndarray")
    for a, b in pairs:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    rep = np.array([root(i) for i in range(len(pts))])
    merged = int(np.sum(rep != np.arange(len(pts))))
    if not merged:
        return mesh, 0
    g = rep[f]
    keep = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])
    used, inverse = np.unique(g[keep], return_inverse=True)
    vectors = [FreeCAD.Vector(*q) for q in pts[used]]
    tris = [tuple(int(i) for i in row) for row in inverse.reshape(-1, 3)]
    return Mesh.Mesh((vectors, tris)), merged


def read_binary_stl(path: str) -> np.ndarray:
    """Facet corners of a binary STL file, shape (n, 3, 3), float32 as stored."""
    with open(path, "rb") as fh:
        data = fh.read()
    n = int.from_bytes(data[80:84], "little")
    if len(data) != 84 + 50 * n:
        raise ExportError(f"{path}: not a binary STL file ({len(data)} bytes for {n} facets)")
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    return np.frombuffer(data, dtype=rec, count=n, offset=84)["v"]


def stl_file_topology(path: str) -> Dict[str, Any]:
    """Closedness of an STL file as a slicer sees it: corners are the same vertex exactly when
    their stored coordinates are equal.  Every edge must be used by two facets, once in each
    direction (consistent orientation); volume by the divergence theorem."""
    v = read_binary_stl(path).astype(float) + 0.0          # -0.0 and 0.0 are one coordinate
    uniq, idx = np.unique(v.reshape(-1, 3), axis=0, return_inverse=True)
    f = idx.reshape(-1, 3)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    und = np.sort(directed, axis=1)
    _, counts = np.unique(und, axis=0, return_counts=True)
    _, dcounts = np.unique(directed, axis=0, return_counts=True)
    vol = float(np.sum(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2]))) / 6.0)
    return {"file_facets": int(len(f)), "file_vertices": int(len(uniq)),
            "file_boundary_edges": int(np.sum(counts == 1)),
            "file_nonmanifold_edges": int(np.sum(counts > 2)),
            "file_orientation_consistent": bool(np.all(dcounts == 1)),
            "file_volume_mm3": vol}


def mesh_edge_use(mesh) -> Dict[str, int]:
    """Count how many facets use each (undirected) mesh edge.  A closed 2-manifold surface
    (watertight) has every edge used by exactly two facets."""
    _points, facets = mesh.Topology
    f = np.asarray(facets, dtype=np.int64).reshape(-1, 3)
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    edges.sort(axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return {"edges": int(len(counts)), "boundary_edges": int(np.sum(counts == 1)),
            "nonmanifold_edges": int(np.sum(counts > 2))}


def stl_checks(mesh, solid_volume: float) -> Dict[str, Any]:
    """Watertightness checks of a mesh: FreeCAD's own and an independent edge count."""
    use = mesh_edge_use(mesh)
    checks = {
        "facets": int(mesh.CountFacets),
        "points": int(mesh.CountPoints),
        "is_solid": bool(mesh.isSolid()),
        "has_nonmanifolds": bool(mesh.hasNonManifolds()),
        "components": int(mesh.countComponents()),
        **use,
        "volume_mm3": float(mesh.Volume),
        "volume_rel_error": float(abs(mesh.Volume - solid_volume) / solid_volume),
    }
    checks["watertight"] = bool(checks["is_solid"] and not checks["has_nonmanifolds"]
                                and checks["components"] == 1 and use["boundary_edges"] == 0
                                and use["nonmanifold_edges"] == 0)
    return checks


def topology_defects(shape) -> Dict[str, int]:
    """Defects of a solid's boundary that break meshing although ``isValid()`` passes: faces
    whose wires are not all closed, and edges used by fewer than two faces (dangling)."""
    open_wire_faces = sum(1 for f in shape.Faces if not all(w.isClosed() for w in f.Wires))
    dangling = sum(1 for e in shape.Edges if len(shape.ancestorsOfType(e, Part.Face)) < 2)
    return {"faces_with_open_wires": open_wire_faces, "dangling_edges": dangling}


def _file_entry(out_dir: str, name: str, fmt: str, content: str) -> Dict[str, Any]:
    path = os.path.join(out_dir, name)
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return {"name": name, "format": fmt, "content": content,
            "bytes": os.path.getsize(path), "sha256": h.hexdigest()}


def _write_assembly_step(shapes: Sequence, names: Sequence[str], path: str):
    """One STEP file with both solids as named parts (FreeCAD's Import module); a plain
    compound if Import is not available."""
    try:
        import Import
    except ImportError:                                            # pragma: no cover
        Part.makeCompound(list(shapes)).exportStep(path)
        return
    doc = _new_document("LineGearExportAssembly")
    try:
        objs = []
        for shape, name in zip(shapes, names):
            o = doc.addObject("Part::Feature", name)
            o.Label = name
            o.Shape = shape
            objs.append(o)
        Import.export(objs, path)
    finally:
        FreeCAD.closeDocument(doc.Name)


def _new_document(name: str):
    try:
        return FreeCAD.newDocument(name, hidden=True)
    except TypeError:
        return FreeCAD.newDocument(name)


def write_sliding(params: PairParameters, out_dir: str, points: int = 201):
    """sliding.csv (columns t,sigma1,sigma2, Eq. 26) and sliding.png (the CLI's plot)."""
    from ..plotting import plot_sliding
    series = sl.series([(params.name, params)], points)
    sl.write_csv(os.path.join(out_dir, "sliding.csv"), series)
    plot_sliding(series, os.path.join(out_dir, "sliding.png"),
                 title=f"Sliding rates — {params.name}")


def build_report(params: PairParameters, phi: float, source: Optional[str]) -> Dict[str, Any]:
    """The part of report.json that follows from the parameters and the placement alone."""
    from .. import __version__
    e = sl.extrema(params)
    sliding = {s: {"min": e[f"{s}_min"], "min_t": e[f"{s}_min_t"], "max": e[f"{s}_max"],
                   "max_t": e[f"{s}_max_t"], "absmax": e[f"{s}_absmax"]}
               for s in ("sigma1", "sigma2")}
    sliding["rms"] = e["rms"]
    derived = {k: {"value": v, "unit": u, "description": d}
               for k, (v, u, d) in derived_quantities(params).items()}
    from ..core import assembly as asm
    crossing = asm.axes_crossing(params)
    report = {
        "schema": REPORT_SCHEMA_ID,
        "schema_version": REPORT_SCHEMA_VERSION,
        "linegear_version": __version__,
        "freecad_version": ".".join(FreeCAD.Version()[:3]),
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "design": {
            "name": params.name,
            "source": source,
            "inputs": params.to_design(resolved=False),
            "resolved": params.to_design(resolved=True),
        },
        "derived": derived,
        "contact_ratio": params.contact_ratio,
        "sliding": sliding,
        "assembly": {
            "frame": "driving axis +Z through the origin; driven axis u2 through O2 "
                     "(docs/math.md §4); lengths in mm",
            "meshing_angle_deg": phi / DEG,
            "shaft_angle_deg": params.theta0 / DEG,
            "axes_crossing": None if crossing is None else [float(v) for v in crossing],
            "center_distance": params.center_distance,
            "ratio_convention": {
                "ratio": params.i,
                "signed_ratio": -params.i,
                "driving": "turns by +φ about its axis direction (+Z)",
                "driven": "turns by −φ/i about its axis direction u2",
                "definition": "signed_ratio = ω1/ω2, each angular velocity measured about its "
                              "own axis direction; |signed_ratio| = i = N2/N1",
            },
        },
        "wheels": {},
        "stl": None,
        "checks": {},
        "problems": [],
        "files": [],
        "timings_s": {},
    }
    for name, j in WHEELS:
        report["wheels"][name] = {"teeth": params.N1 if j == 1 else params.N2,
                                  "axis": wheel_axis(params, j, phi)}
    return report


# ---------------------------------------------------------------------------------------------
# export_pair: parameters -> solids -> one small writer per format -> report -> publish
# ---------------------------------------------------------------------------------------------
@dataclass
class _Export:
    """What the writers share: the pair, its placed solids, the staging folder, the report."""
    params: PairParameters
    phi: float
    folder: str                          # the staging folder (moved into place at the end)
    formats: tuple
    report: Dict[str, Any]
    say: Callable[[str], None]
    stl_deflection: Optional[float]      # mm, or None: relative to each wheel's size
    stl_relative: float
    facet_budget: int
    shapes: tuple = ()
    doc: Any = None
    pair: Any = None
    files: list = field(default_factory=list)
    timings: Dict[str, float] = field(default_factory=dict)
    meshes: Dict[str, Any] = field(default_factory=dict)     # welded meshes (STL, 3MF)
    flanks: Dict[str, str] = field(default_factory=dict)     # wheel -> shapes.flanks_built
    with_stand: bool = False
    stand: Any = None                    # the stand's solid (assembly frame), with_stand
    stand_layout: Any = None

    def parts(self):
        """(file stem, part name, solid) of every solid exported: wheels, then the stand."""
        out = [(name, role, shape) for (name, _j), role, shape
               in zip(WHEELS, ("DrivingGear", "DrivenGear"), self.shapes)]
        if self.stand is not None:
            out.append(("stand", "Stand", self.stand))
        return out

    def path(self, name: str) -> str:
        return os.path.join(self.folder, name)

    def add_file(self, name: str, fmt: str, content: str):
        self.files.append(_file_entry(self.folder, name, fmt, content))


def export_pair(params_or_pair, out_dir: str, formats: Iterable[str] = DEFAULT_FORMATS,
                stl_deflection: Optional[float] = None,
                progress: Optional[Callable[[str], None]] = None,
                stl_relative_deflection: float = DEFAULT_STL_RELATIVE_DEFLECTION,
                facet_budget: int = STL_FACET_BUDGET, sliding: bool = True,
                stand: bool = False,
                strength: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """Write the pair's files into the folder ``out_dir`` and return the report (also saved as
    report.json).  ``params_or_pair``: PairParameters, a design dict, a design-file path or a
    LineGearPair document object (its MeshingAngle is kept).  ``formats``: any of
    step, stl, brep, fcstd, 3mf (default: all but 3mf); ``sliding``: also sliding.csv and
    sliding.png (the workbench's export panel writes them only when ticked).  STL (and 3MF)
    chordal deflection: ``stl_deflection`` mm, or by default ``stl_relative_deflection`` × each
    wheel's bounding-box diagonal; a wheel whose mesh would exceed ``facet_budget`` facets is
    refused (DesignError naming --stl-deflection).  ``stand``: also the pair's test stand
    (model.stand), in every format asked for (stand.step/.stl/.brep/.3mf, a part of
    assembly.step and assembly.3mf, a LineGearStand in pair.FCStd), measured against the
    wheels over a full turn (report ``stand``).  ``strength``: {torque, speed, friction,
    material} puts core.strength.report (contact and efficiency along t, no FEM) into the
    report under "strength".

    The files are written into a staging folder beside ``out_dir`` and moved into place only
    when complete and checked: ``out_dir`` is replaced as a whole (it must be new, empty or an
    earlier export), and a failed export leaves the previous one untouched.  An export whose
    files were all written but failed a check (``report["problems"]``) is put in place with
    its report and then raises ExportError."""
    formats = _check_options(formats, stl_deflection, stl_relative_deflection, facet_budget)
    say = progress or (lambda stage: None)
    t_all = time.perf_counter()

    say("parameters")
    params, phi, source = resolve_params(params_or_pair)
    final = os.path.abspath(out_dir)
    outfolder.check_output_folder(final)
    os.makedirs(os.path.dirname(final), exist_ok=True)
    outfolder.remove_stale_staging(final)
    staging = outfolder.staging_folder(final)
    os.mkdir(staging)
    job = _Export(params, phi, staging, formats, build_report(params, phi, source), say,
                  stl_deflection, float(stl_relative_deflection), facet_budget,
                  with_stand=bool(stand))
    try:
        try:
            if job.with_stand:
                from ..core import stand as ST
                job.stand_layout = ST.layout(params)        # DesignError before any work
            if strength:
                _timed(job, "strength", lambda j: _add_strength(j, strength))
            _timed(job, "solids", _build_solids)
            _describe_wheels(job)
            if job.with_stand:
                _timed(job, "stand", _measure_stand)
            for fmt, writer in WRITERS:
                if fmt in formats:
                    _timed(job, fmt, writer)
            if sliding:
                _timed(job, "sliding", _write_sliding)
        finally:
            if job.doc is not None:
                FreeCAD.closeDocument(job.doc.Name)
        report = job.report
        report["files"] = job.files
        job.timings["total"] = time.perf_counter() - t_all
        report["timings_s"] = job.timings
        problems = validate_report(report)
        if problems:                                                # a bug of ours
            raise ExportError("report.json does not match its schema: " + "; ".join(problems[:5]))
        say("report")
        _write_json(job.path("report.json"), report)
        _verify_folder(job)
        outfolder.publish(staging, final)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if report["problems"]:
        raise ExportError(f"{params.name}: " + "; ".join(report["problems"])
                          + " (all files and report.json were written)")
    return report


def _check_options(formats, stl_deflection, stl_relative_deflection, facet_budget) -> tuple:
    formats = tuple(dict.fromkeys(f.lower() for f in formats))
    for f in formats:
        if f not in FORMATS:
            raise DesignError("formats", f, ", ".join(FORMATS), "unknown export format")
    if stl_deflection is not None:
        _positive("stl_deflection", stl_deflection, "> 0 mm",
                  "the STL chordal deflection must be a positive length")
    _positive("stl_relative_deflection", stl_relative_deflection, "(0, 1)",
              "a fraction of the bounding-box diagonal", below=1.0)
    if isinstance(facet_budget, bool) or not isinstance(facet_budget, int) or facet_budget < 4:
        raise DesignError("facet_budget", facet_budget, "an integer ≥ 4",
                          "the STL facet budget per wheel")
    return formats


def _positive(name, value, allowed, reason, below=math.inf):
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or not 0 < value < below:
        raise DesignError(name, value, allowed, reason)


def _add_strength(job: _Export, options: Dict[str, Any]):
    from ..core.strength import report as strength_report
    job.report["strength"] = strength_report(job.params, **options)


def _timed(job: _Export, stage: str, fn):
    job.say(stage)
    t0 = time.perf_counter()
    fn(job)
    job.timings[stage] = job.timings.get(stage, 0.0) + time.perf_counter() - t0


def _write_json(path: str, value):
    import json
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(value, fh, indent=2, ensure_ascii=False)
        fh.write("\n")


def _verify_folder(job: _Export):
    """The staging folder holds exactly the listed files (and report.json), as listed."""
    listed = {f["name"]: f for f in job.files}
    present = set(os.listdir(job.folder))
    if present != set(listed) | {"report.json"}:
        raise ExportError(f"{job.params.name}: the export folder does not hold the listed files "
                          f"(extra: {sorted(present - set(listed) - {'report.json'})}, missing: "
                          f"{sorted(set(listed) | {'report.json'} - present)})")
    for name, f in listed.items():
        if os.path.getsize(job.path(name)) != f["bytes"]:
            raise ExportError(f"{job.params.name}: {name} changed after it was written")


def _build_solids(job: _Export):
    """The placed wheel solids; with FCStd, the document's own wheels (built once, identical);
    the stand's likewise."""
    if "fcstd" in job.formats:
        job.doc, job.pair = _pair_document(job.params, job.phi, job.say)
        wheels = _model().wheels(job.pair)
        job.shapes = tuple(w.Shape.copy() for w in wheels)
        job.flanks = {name: getattr(w, "Flanks", "") for (name, _j), w in zip(WHEELS, wheels)}
        if job.with_stand:
            from .stand import make_stand
            job.say("solids: stand")
            obj = make_stand(job.doc, job.pair, recompute=False)
            job.doc.recompute()
            _raise_unless_recomputed(job.doc, job.params)
            job.stand = obj.Shape.copy()
    else:
        job.shapes = tuple(build_pair_shapes(job.params, job.phi, progress=job.say))
        # what the builds just made the flanks of (shapes keeps the last build's note)
        from . import shapes
        job.flanks = {name: shapes.flanks_built(job.params, j) for name, j in WHEELS}
        if job.with_stand:
            from .stand import build_stand
            job.say("solids: stand")
            job.stand = build_stand(job.params, job.stand_layout)


def _measure_stand(job: _Export):
    """The stand against the wheels (model.stand.measure, the wheels at driving angle 0 turned
    through a full turn each), its problems reported."""
    from .stand import measure
    job.say("stand: measuring the clearances over a turn")
    wheels = [shape.copy() for shape in job.shapes]
    m = measure(job.params, job.stand, wheels, stand=job.stand_layout)
    bb = job.stand.BoundBox
    m["bound_box"] = {"min": [bb.XMin, bb.YMin, bb.ZMin], "max": [bb.XMax, bb.YMax, bb.ZMax]}
    m["stand_clearance_mm"] = job.params.value("stand_clearance")
    job.report["stand"] = m
    gap = job.params.value("stand_clearance")
    for name, w in m["wheels"].items():
        if w["least_distance_mm"] < gap - 1e-6:
            job.report["problems"].append(f"the stand comes within {w['least_distance_mm']:.4g} "
                                          f"mm of the {name} wheel (stand clearance {gap:g} mm)")
    for name, a in m["axes"].items():
        if a["seats"] < 2 or a["max_deviation_mm"] > 1e-6:
            job.report["problems"].append(f"the {name} bearing seats are off the {name} axis: "
                                          f"{a}")
    if not m["valid"] or m["solids"] != 1:
        job.report["problems"].append(f"the stand is not one valid solid ({m['solids']} solids)")


def _describe_wheels(job: _Export):
    for (name, _j), shape in zip(WHEELS, job.shapes):
        _check_solid(shape, f"{job.params.name}: {name} wheel")
        bb = shape.BoundBox
        job.report["wheels"][name].update({
            "volume_mm3": float(shape.Volume),
            "area_mm2": float(shape.Area),
            "center_of_mass": _vec(shape.Solids[0].CenterOfMass),
            "bound_box": {"min": [bb.XMin, bb.YMin, bb.ZMin], "max": [bb.XMax, bb.YMax, bb.ZMax]},
            "faces": len(shape.Faces),
            "valid": bool(shape.isValid()),
            "topology": topology_defects(shape),
            "flanks": job.flanks.get(name, ""),
        })


def _write_step(job: _Export):
    for name, _role, shape in job.parts():
        job.say(f"step: {name}.step")
        shape.exportStep(job.path(f"{name}.step"))
        job.add_file(f"{name}.step", "step", f"{name} wheel solid" if name != "stand" else
                     "the test stand's solid")
    job.say("step: assembly.step")
    parts = job.parts()
    _write_assembly_step([s for _n, _r, s in parts], [r for _n, r, _s in parts],
                         job.path("assembly.step"))
    job.add_file("assembly.step", "step", "both wheels, named DrivingGear and DrivenGear"
                 + (", and the stand, named Stand" if job.stand is not None else ""))
    job.say("step: reading back")
    job.report["checks"]["step_readback"] = step_readback(
        job.folder, job.shapes, job.report["problems"],
        extra=[("stand", job.stand)] if job.stand is not None else ())


def _write_stl(job: _Export):
    stl = job.report["stl"] = {
        "binary": True, "linear_deflection_mm": None,
        "relative_deflection": job.stl_relative if job.stl_deflection is None else None,
        "angular_deflection_rad": STL_ANGULAR_DEFLECTION, "facet_budget": job.facet_budget,
        "wheels": {}}
    # every wheel's facet count is estimated (and refused if over the budget) before the
    # first long meshing starts
    plans = [(name, shape, stl_plan(shape, job.stl_deflection, job.stl_relative,
                                    job.facet_budget, name, job.say))
             for (name, _j), shape in zip(WHEELS, job.shapes)]
    for name, shape, plan in plans:
        stl["wheels"][name] = _write_wheel_stl(job, name, shape, plan)
    stl["linear_deflection_mm"] = min(w["linear_deflection_mm"] for w in stl["wheels"].values())
    if job.stand is not None:
        plan = stl_plan(job.stand, job.stl_deflection, job.stl_relative, job.facet_budget,
                        "stand", job.say)
        job.report["stand"]["stl"] = _write_wheel_stl(job, "stand", job.stand, plan)


def _write_wheel_stl(job: _Export, name: str, shape, plan: Dict[str, Any]) -> Dict[str, Any]:
    import Mesh
    job.say(f"stl: {name} wheel, meshing ~{plan['estimated_facets']:.3g} facets at "
            f"{plan['deflection']:.3g} mm")
    mesh, deflection, tries = closed_mesh(shape, plan, job.facet_budget, job.say, name)
    mesh, welded = weld_points(mesh)
    job.meshes[name] = (mesh, deflection)
    path = job.path(f"{name}.stl")
    mesh.write(path)                                         # .stl: binary STL
    # check the file as it is read back: FreeCAD's mesh checks and our own exact vertex
    # matching of the stored coordinates
    job.say(f"stl: {name} wheel, checking")
    checks = stl_checks(Mesh.Mesh(path), shape.Volume)
    checks["welded_points"] = welded
    checks.update(stl_file_topology(path))
    checks["watertight"] = bool(checks["watertight"] and checks["file_boundary_edges"] == 0
                                and checks["file_nonmanifold_edges"] == 0
                                and checks["file_orientation_consistent"])
    checks["linear_deflection_mm"] = deflection
    checks["mesh_attempts"] = tries
    checks["estimated_facets"] = plan["estimated_facets"]
    checks["diagonal_mm"] = plan["diagonal"]
    part = f"{name} wheel" if name != "stand" else "the test stand"
    if checks["watertight"]:
        what = f"{part}, binary STL, watertight"
    else:
        what = f"{part}, binary STL, NOT watertight"
        topo = job.report["wheels"][name]["topology"] if name != "stand" else \
            topology_defects(shape)
        job.report["problems"].append(
            f"the {name} STL mesh is not watertight ({checks['boundary_edges']} open "
            f"mesh edges, {checks['nonmanifold_edges']} non-manifold, "
            f"{checks['components']} components); the {name} solid has "
            f"{topo['faces_with_open_wires']} faces with open wires and "
            f"{topo['dangling_edges']} edges used by a single face")
    job.add_file(f"{name}.stl", "stl", what)
    return checks


def _write_brep(job: _Export):
    for name, _role, shape in job.parts():
        shape.exportBrep(job.path(f"{name}.brep"))
        job.add_file(f"{name}.brep", "brep", f"{name} wheel solid" if name != "stand" else
                     "the test stand's solid")


def _write_fcstd(job: _Export):
    job.doc.saveAs(job.path("pair.FCStd"))
    job.report["fcstd"] = {"pair_object": job.pair.Name,
                           "objects": [{"name": o.Name, "type": o.TypeId, "label": o.Label}
                                       for o in job.doc.Objects]}
    job.add_file("pair.FCStd", "fcstd", "parametric FreeCAD document with a live LineGearPair")


def _write_sliding(job: _Export):
    write_sliding(job.params, job.folder)
    job.add_file("sliding.csv", "csv", "t,sigma1,sigma2 (Eq. 26)")
    job.add_file("sliding.png", "png", "σ1, σ2 against t")


def _placed_mesh(job: _Export, name: str, shape):
    """(welded mesh of a placed solid, its deflection): the STL writer's, or made here with
    the same deflection and facet budget."""
    if name not in job.meshes:
        plan = stl_plan(shape, job.stl_deflection, job.stl_relative, job.facet_budget, name,
                        job.say)
        job.say(f"3mf: {name}, meshing ~{plan['estimated_facets']:.3g} facets")
        mesh, deflection, _tries = closed_mesh(shape, plan, job.facet_budget, job.say, name)
        job.meshes[name] = (weld_points(mesh)[0], deflection)
    return job.meshes[name]


def bottom_face_area(shape) -> float:
    """Area of the planar faces at the lowest z of a solid (its face on the build plate)."""
    bb = shape.BoundBox
    return float(sum(f.Area for f in shape.Faces if isinstance(f.Surface, Part.Plane)
                     and f.BoundBox.ZMax - bb.ZMin <= 1e-7))


def _matrix(placement) -> np.ndarray:
    m = placement.toMatrix()
    return np.array([[m.A11, m.A12, m.A13, m.A14], [m.A21, m.A22, m.A23, m.A24],
                     [m.A31, m.A32, m.A33, m.A34], [0.0, 0.0, 0.0, 1.0]])


STAND_PRINT_ROTATION = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
# x about +90°: the stand's base (its normal −y in the assembly frame) onto the plate (−z)


def _write_3mf(job: _Export):
    """print.3mf: the wheels in their own curve frames (back down, teeth up) laid flat side by
    side; stand.3mf (with the stand): the stand on its base; assembly.3mf: everything in
    assembly position.  All read back and checked."""
    from . import print3mf as P3
    placed = []
    for stem, role, shape in job.parts():
        mesh, deflection = _placed_mesh(job, stem, shape)
        placed.append((stem, role, shape, P3.mesh_arrays(mesh), deflection))
    out = {"print": {"file": "print.3mf", "gap_mm": P3.PRINT_GAP, "objects": {}},
           "assembly": {"file": "assembly.3mf", "objects": {}}}
    wheels = [q for q in placed if q[0] != "stand"]
    local = [P3.transformed(pts, np.linalg.inv(_matrix(shape.Placement)))
             for _n, _r, shape, (pts, _t), _d in wheels]
    laid = P3.side_by_side([P3.lay_flat(q) for q in local])
    layouts = [("print.3mf", [(w, q0, q, None) for w, q0, q in zip(wheels, local, laid)])]
    if job.stand is not None:
        st = [q for q in placed if q[0] == "stand"][0]
        layouts.append(("stand.3mf", [(st, st[3][0], P3.lay_flat(st[3][0], STAND_PRINT_ROTATION),
                                       STAND_PRINT_ROTATION)]))
        out["stand"] = {"file": "stand.3mf", "objects": {}}
    for file, items in layouts:
        job.say(f"3mf: {file}")
        P3.write_3mf(job.path(file), [(w[1], q, w[3][1]) for w, _q0, q, _rot in items])
        back = P3.read_3mf(job.path(file))
        key = "print" if file == "print.3mf" else "stand"
        for (stem, role, shape, _m, d), q0, q, rot in items:
            checks = _check_3mf_object(job, file, role, back, shape.Volume, d)
            if checks is None:
                continue
            # the layout moved the (turned) part by a translation: find it, and the solid's
            # face on the plate in the same pose
            turned = q0 if rot is None else q0 @ rot.T
            shift = q[0] - turned[0]
            pose = shape.copy()
            pose.Placement = FreeCAD.Placement() if rot is None else \
                FreeCAD.Placement(_rotation_matrix(rot)).multiply(shape.Placement)
            checks["axis"] = {"origin": [float(shift[0]), float(shift[1]), 0.0],
                              "direction": [0.0, 0.0, 1.0]}
            checks["bottom_face_area_mm2"] = bottom_face_area(pose)
            checks["on_plate"] = bool(abs(checks["bound_box"]["min"][2]) <= P3.FLAT_TOL)
            err = abs(checks["bottom_area_mm2"] - checks["bottom_face_area_mm2"]) / \
                max(checks["bottom_face_area_mm2"], 1e-300)
            checks["bottom_area_rel_error"] = float(err)
            if not checks["on_plate"] or err > 0.01 or checks["bottom_up_area_mm2"] > 0:
                job.report["problems"].append(
                    f"{file}: {role} does not lie flat on its back face (lowest z "
                    f"{checks['bound_box']['min'][2]:.3g} mm, area on the plate "
                    f"{checks['bottom_area_mm2']:.6g} mm² for a face of "
                    f"{checks['bottom_face_area_mm2']:.6g} mm²)")
            out[key]["objects"][role] = checks
    boxes = [c["bound_box"] for c in out["print"]["objects"].values()]
    for a, b in zip(boxes, boxes[1:]):
        if b["min"][0] - a["max"][0] < P3.PRINT_GAP - 1e-6:
            job.report["problems"].append("print.3mf: the parts overlap on the build plate")
    job.add_file("print.3mf", "3mf", "both wheels laid flat on the build plate (back face "
                 "down, teeth up), side by side, named DrivingGear and DrivenGear")
    if job.stand is not None:
        job.add_file("stand.3mf", "3mf", "the test stand on its base, named Stand")
    job.say("3mf: assembly.3mf")
    P3.write_3mf(job.path("assembly.3mf"), [(role, pts, tri) for _n, role, _s, (pts, tri), _d
                                             in placed])
    back = P3.read_3mf(job.path("assembly.3mf"))
    for _n, role, shape, _m, d in placed:
        checks = _check_3mf_object(job, "assembly.3mf", role, back, shape.Volume, d)
        if checks is not None:
            out["assembly"]["objects"][role] = checks
    job.add_file("assembly.3mf", "3mf", "both wheels in assembly position, named DrivingGear "
                 "and DrivenGear" + (", and the stand, named Stand" if job.stand is not None
                                     else ""))
    job.report["3mf"] = out


def _rotation_matrix(rot) -> FreeCAD.Matrix:
    r = np.asarray(rot, dtype=float)
    return FreeCAD.Matrix(r[0, 0], r[0, 1], r[0, 2], 0.0, r[1, 0], r[1, 1], r[1, 2], 0.0,
                          r[2, 0], r[2, 1], r[2, 2], 0.0, 0.0, 0.0, 0.0, 1.0)


def _check_3mf_object(job, file, role, back, volume, deflection):
    """The read-back checks of one object of a 3MF file, problems added to the report."""
    from . import print3mf as P3
    if role not in back:
        job.report["problems"].append(f"{file} has no object named {role}")
        return None
    c = P3.mesh_checks(*back[role])
    c["solid_volume_mm3"] = float(volume)
    c["volume_rel_error"] = float(abs(c["volume_mm3"] - volume) / volume)
    c["linear_deflection_mm"] = float(deflection)
    if not c["watertight"]:
        job.report["problems"].append(
            f"{file}: {role} is not watertight ({c['boundary_edges']} open edges, "
            f"{c['nonmanifold_edges']} non-manifold)")
    return c


# format -> writer, in the order they run (sliding.csv/png are always written last)
WRITERS = (("step", _write_step), ("stl", _write_stl), ("brep", _write_brep),
           ("fcstd", _write_fcstd), ("3mf", _write_3mf))


# ---------------------------------------------------------------------------------------------
# STL deflection and facet budget
# ---------------------------------------------------------------------------------------------
def _mesh(shape, deflection: float):
    import MeshPart
    return MeshPart.meshFromShape(Shape=shape, LinearDeflection=float(deflection),
                                  AngularDeflection=STL_ANGULAR_DEFLECTION, Relative=False)


MESH_ATTEMPTS = 4           # meshings of one solid at most (each 0.75 × finer than the last)
MESH_REFINE = 0.75


def closed_mesh(shape, plan: Dict[str, Any], budget: int, say=None, name: str = "wheel"):
    """(mesh, deflection, attempts): the solid meshed at the plan's deflection, and again at
    finer ones (× MESH_REFINE, at most MESH_ATTEMPTS meshings, within the facet budget) while
    the mesh is not closed and in one piece.  OCC's mesher (BRepMesh) can fold a facet over
    the edge between a generated flank and a small end face at some deflections and not at
    others (measured on Table 1 No. 3's driven wheel with the 30 × 13 flank grid: 16
    non-manifold edges and 17 components at 0.0067 mm and 0.02 mm, closed at 0.005 mm); the
    file's own checks still decide whether the STL is watertight."""
    deflection = plan["deflection"]
    mesh = plan["mesh"] or _mesh(shape, deflection)
    tries = 1
    while tries < MESH_ATTEMPTS and not stl_checks(mesh, shape.Volume)["watertight"]:
        finer = deflection * MESH_REFINE
        if plan["estimated_facets"] * plan["deflection"] / finer > budget:
            break
        if say:
            say(f"stl: {name}, the mesh at {deflection:.3g} mm is not closed: meshing again "
                f"at {finer:.3g} mm")
        deflection, tries = finer, tries + 1
        mesh = _mesh(shape, deflection)
    return mesh, deflection, tries


def stl_plan(shape, deflection: Optional[float], relative: float, budget: int,
             name: str = "wheel", say=None) -> Dict[str, Any]:
    """The chordal deflection of a wheel's STL and its estimated facet count; DesignError
    naming --stl-deflection if the estimate exceeds ``budget``.

    A copy is meshed at a coarse probe deflection (STL_PROBE_RELATIVE × the bounding-box
    diagonal, or the target itself if coarser).  The relative default is taken of the probe
    mesh's diagonal (tight: OCC's own box of B-spline faces holds their poles).  The estimate
    scales the probe's facets by probe/target deflection: at fine deflections the count grows
    as 1/deflection on doubly curved faces and slower on the others, so it is an upper bound
    there.  When the target is the probe deflection, its mesh is returned as ``mesh``."""
    loose = float(shape.BoundBox.DiagonalLength)
    probe_deflection = STL_PROBE_RELATIVE * loose
    if deflection is not None:
        probe_deflection = max(probe_deflection, float(deflection))
    if say:
        say(f"stl: {name} wheel, estimating the facets")
    probe = _mesh(shape.copy(), probe_deflection)
    diag = float(probe.BoundBox.DiagonalLength) or loose
    target = float(deflection) if deflection is not None else relative * diag
    if target > probe_deflection:                   # a coarse default: mesh at the target
        probe_deflection = target
        probe = _mesh(shape.copy(), target)
    estimate = probe.CountFacets * probe_deflection / target
    if estimate > budget:
        need = probe_deflection * probe.CountFacets / budget
        how = (f"the default {relative:g} × the {name} wheel's bounding-box diagonal "
               f"{diag:.4g} mm" if deflection is None else "as given")
        raise DesignError("--stl-deflection", target, f"≥ {need:.3g} mm for this wheel",
                          f"the {name} STL mesh at this chordal deflection ({how}) would have "
                          f"about {estimate:.3g} facets, over the budget of {budget:g} per wheel")
    return {"deflection": target, "estimated_facets": int(round(estimate)), "diagonal": diag,
            "mesh": probe if probe_deflection == target else None}


def step_tolerance_bound(shape) -> float:
    """|ΔV| a faithful re-read may show: the surface area times the largest edge tolerance
    of the solid (its faces are only defined to within the tolerance of their edges)."""
    return float(shape.Area * max([e.Tolerance for e in shape.Edges] or [0.0]))


STEP_DEVIATION = 1e-4        # mm: re-read faces this close to the exported ones are theirs


def step_deviation(read, shape, points_per_face: int = 24) -> float:
    """Largest distance (mm) of the re-read solid's faces from the exported ones, face by face
    in file order (a STEP round trip keeps it): up to ``points_per_face`` vertices of each
    re-read face's coarse tessellation, boundary included, against the exported (trimmed)
    face, and the same the other way.  inf when the number of faces differs."""
    if len(read.Faces) != len(shape.Faces):
        return math.inf
    worst = 0.0
    for f, g in zip(shape.Faces, read.Faces):
        for a, b in ((g, f), (f, g)):               # both ways: a face grown or shrunk
            points, _ = a.tessellate(0.05 * max(a.BoundBox.DiagonalLength, 1e-3))
            for q in points[:: max(1, len(points) // points_per_face)]:
                worst = max(worst, float(Part.Vertex(q).distToShape(b)[0]))
    return worst


def _same_volume(read, shape, bound) -> Dict[str, Any]:
    """Is the re-read solid the exported one?  Its volume agrees within 1e-6 relative or the
    tolerance bound, or else its faces lie within STEP_DEVIATION (0.1 µm) of the exported ones
    both ways (``step_deviation``).  OCC integrates a face over its 2D boundary curves, which a
    STEP reader computes anew: for Table 1 No. 1's driven wheel the re-read volume differs by
    1.4e-5 relative (0.076 mm³, beyond area × edge tolerance), a tip face of the parallel pair's
    driving wheel by 0.001 mm² in area, while re-read and exported faces lie within 1e-11 mm
    of each other (measured): the same faces, integrated over other 2D curves."""
    dv = abs(read.Volume - shape.Volume)
    out = {"volume_rel_error": float(dv / shape.Volume), "tolerance_bound_mm3": bound}
    if dv <= 1e-6 * shape.Volume or dv <= bound:
        out["same"] = True
        return out
    out["deviation_mm"] = step_deviation(read, shape)
    out["same"] = out["deviation_mm"] <= STEP_DEVIATION
    return out


def step_readback(out_dir: str, shapes, problems: list, extra=()) -> Dict[str, Any]:
    """Read the STEP files back: validity, solid count and volume against the exported solid
    (``_same_volume``); anything else is added to ``problems``.  ``extra``: (file stem, solid)
    of more parts (the stand), also in assembly.step."""
    out = {}
    extra = list(extra)
    for name, shape in [(name, shape) for (name, _j), shape in zip(WHEELS, shapes)] + extra:
        r = Part.read(os.path.join(out_dir, f"{name}.step"))
        check = _same_volume(r, shape, step_tolerance_bound(shape))
        same = check.pop("same")
        out[name] = {"valid": bool(r.isValid()), "solids": len(r.Solids), **check,
                     "max_edge_tolerance_mm": float(max(e.Tolerance for e in shape.Edges))}
        if not (out[name]["valid"] and out[name]["solids"] == 1 and same):
            problems.append(f"{name}.step does not read back as the exported solid: "
                            f"{out[name]}")
    r = Part.read(os.path.join(out_dir, "assembly.step"))
    every = list(shapes) + [s for _n, s in extra]
    solids = sorted(r.Solids, key=lambda s: s.Volume)
    ok = len(solids) == len(every)
    checks = [_same_volume(a, b, step_tolerance_bound(b))
              for a, b in zip(solids, sorted(every, key=lambda s: s.Volume))] if ok else []
    total = sum(s.Volume for s in every)
    out["assembly"] = {"valid": bool(r.isValid()), "solids": len(r.Solids),
                       "volume_rel_error": float(abs(sum(s.Volume for s in r.Solids) - total)
                                                 / total),
                       "tolerance_bound_mm3": sum(step_tolerance_bound(s) for s in every)}
    if any("deviation_mm" in c for c in checks):
        out["assembly"]["deviation_mm"] = max(c.get("deviation_mm", 0.0) for c in checks)
    if not (out["assembly"]["valid"] and ok and all(c["same"] for c in checks)):
        problems.append(f"assembly.step does not read back as its {len(every)} solids: "
                        f"{out['assembly']}")
    return out


def _pair_document(params: PairParameters, phi: float, say=None):
    """(document, LineGearPair): a new document made by the model's make_pair (so it holds
    the LineGear proxies), at meshing angle φ, recomputed wheel by wheel and checked.  A
    feature that does not recompute raises ExportError with its own message (the cause)."""
    say = say or (lambda stage: None)
    doc = _new_document("LineGearExport")
    try:
        pair = make_pair(doc, params, recompute=False)
        pair.MeshingAngle = phi / DEG                # PropertyAngle: degrees
        for (name, _j), wheel in zip(WHEELS, _model().wheels(pair)):
            say(f"solids: {name} wheel")
            doc.recompute([wheel])
            _raise_unless_recomputed(doc, params)
        say("solids: curves")
        doc.recompute()
        _raise_unless_recomputed(doc, params)
    except BaseException:
        FreeCAD.closeDocument(doc.Name)
        raise
    return doc, pair


def _raise_unless_recomputed(doc, params: PairParameters):
    bad = [o for o in doc.Objects if "Invalid" in o.State or "Error" in o.State]
    if bad:
        causes = "; ".join(f"{o.Name}: {o.getStatusString() or 'failed'}" for o in bad)
        raise ExportError(f"{params.name}: the document does not recompute: {causes}")


# ---------------------------------------------------------------------------------------------
# report.json schema: a JSON-schema-like dictionary and a small validator (no jsonschema on
# Debian 12 by default).  Types: object, array, number, integer, string, boolean, null, or a
# list of those.  Keys: required, properties, additional (schema of other values), items,
# min_items, max_items, enum, minimum.
# ---------------------------------------------------------------------------------------------
_NUM = {"type": "number"}
_VEC3 = {"type": "array", "items": _NUM, "min_items": 3, "max_items": 3}
_UNIT_VEC3 = dict(_VEC3, unit=True)
_AXIS = {"type": "object", "required": ["origin", "direction"],
         "properties": {"origin": _VEC3, "direction": _UNIT_VEC3}}
_EXTREMA = {"type": "object", "required": ["min", "min_t", "max", "max_t", "absmax"],
            "properties": {k: _NUM for k in ("min", "min_t", "max", "max_t", "absmax")}}
_DESIGN_DICT = design_schema()          # generated from core.params.INPUTS
_WHEEL = {"type": "object",
          "required": ["teeth", "axis", "volume_mm3", "area_mm2", "center_of_mass", "bound_box",
                       "faces", "valid", "topology", "flanks"],
          "properties": {"teeth": {"type": "integer", "minimum": 1}, "axis": _AXIS,
                         "flanks": {"type": "string"},
                         "volume_mm3": {"type": "number", "minimum": 0},
                         "area_mm2": {"type": "number", "minimum": 0},
                         "center_of_mass": _VEC3,
                         "bound_box": {"type": "object", "required": ["min", "max"],
                                       "properties": {"min": _VEC3, "max": _VEC3}},
                         "faces": {"type": "integer", "minimum": 1},
                         "valid": {"type": "boolean", "enum": [True]},
                         "topology": {"type": "object",
                                      "required": ["faces_with_open_wires", "dangling_edges"],
                                      "additional": {"type": "integer", "minimum": 0}}}}
_STL_WHEEL = {"type": "object",
              "required": ["facets", "points", "is_solid", "has_nonmanifolds", "components",
                           "edges", "boundary_edges", "nonmanifold_edges", "volume_mm3",
                           "volume_rel_error", "welded_points", "file_facets",
                           "file_vertices", "file_boundary_edges", "file_nonmanifold_edges",
                           "file_orientation_consistent", "file_volume_mm3", "watertight",
                           "linear_deflection_mm"],
              "properties": {"facets": {"type": "integer", "minimum": 4},
                             "points": {"type": "integer", "minimum": 4},
                             "is_solid": {"type": "boolean"},
                             "has_nonmanifolds": {"type": "boolean"},
                             "components": {"type": "integer"},
                             "edges": {"type": "integer"},
                             "boundary_edges": {"type": "integer"},
                             "nonmanifold_edges": {"type": "integer"},
                             "volume_mm3": _NUM, "volume_rel_error": _NUM,
                             "welded_points": {"type": "integer", "minimum": 0},
                             "file_facets": {"type": "integer", "minimum": 4},
                             "file_vertices": {"type": "integer", "minimum": 4},
                             "file_boundary_edges": {"type": "integer", "minimum": 0},
                             "file_nonmanifold_edges": {"type": "integer", "minimum": 0},
                             "file_orientation_consistent": {"type": "boolean"},
                             "file_volume_mm3": _NUM,
                             "watertight": {"type": "boolean"},
                             "linear_deflection_mm": {"type": "number", "minimum": 0},
                             "estimated_facets": {"type": "integer", "minimum": 0},
                             "mesh_attempts": {"type": "integer", "minimum": 1},
                             "diagonal_mm": {"type": "number", "minimum": 0}}}
_FILE = {"type": "object", "required": ["name", "format", "content", "bytes", "sha256"],
         "properties": {"name": {"type": "string"},
                        "format": {"type": "string",
                                   "enum": ["step", "stl", "brep", "fcstd", "3mf", "csv",
                                            "png"]},
                        "content": {"type": "string"},
                        "bytes": {"type": "integer", "minimum": 1},
                        "sha256": {"type": "string"}}}
_3MF_OBJECT = {"type": "object",
               "required": ["vertices", "triangles", "boundary_edges", "nonmanifold_edges",
                            "orientation_consistent", "watertight", "volume_mm3",
                            "solid_volume_mm3", "volume_rel_error", "bound_box",
                            "bottom_area_mm2", "linear_deflection_mm"],
               "properties": {**dict.fromkeys(("vertices", "triangles"),
                                              {"type": "integer", "minimum": 4}),
                              **dict.fromkeys(("boundary_edges", "nonmanifold_edges"),
                                              {"type": "integer", "minimum": 0}),
                              **dict.fromkeys(("orientation_consistent", "watertight",
                                               "on_plate"), {"type": "boolean"}),
                              "volume_mm3": _NUM, "solid_volume_mm3": _NUM,
                              "bound_box": {"type": "object", "required": ["min", "max"],
                                            "properties": {"min": _VEC3, "max": _VEC3}},
                              **dict.fromkeys(("volume_rel_error", "bottom_area_mm2",
                                               "bottom_up_area_mm2", "bottom_face_area_mm2",
                                               "bottom_area_rel_error",
                                               "linear_deflection_mm"),
                                              {"type": "number", "minimum": 0}),
                              "axis": _AXIS}}
_3MF_FILE = {"type": "object", "required": ["file", "objects"],
             "properties": {"file": {"type": "string"}, "gap_mm": _NUM,
                            "objects": {"type": "object", "additional": _3MF_OBJECT}}}
REPORT_SCHEMA = {
    "type": "object",
    "required": ["schema", "schema_version", "linegear_version", "freecad_version",
                 "created_utc", "design", "derived", "contact_ratio", "sliding", "assembly",
                 "wheels", "stl", "checks", "problems", "files", "timings_s"],
    "properties": {
        "schema": {"type": "string", "enum": [REPORT_SCHEMA_ID]},
        "schema_version": {"type": "integer", "enum": [REPORT_SCHEMA_VERSION]},
        "linegear_version": {"type": "string"},
        "freecad_version": {"type": "string"},
        "created_utc": {"type": "string"},
        "design": {"type": "object", "required": ["name", "source", "inputs", "resolved"],
                   "properties": {"name": {"type": "string"},
                                  "source": {"type": ["string", "null"]},
                                  "inputs": _DESIGN_DICT,
                                  "resolved": design_schema(resolved=True)}},
        "derived": {"type": "object",
                    "required": [d.key for d in DERIVED],          # core.params.DERIVED
                    "additional": {"type": "object", "required": ["value", "unit", "description"],
                                   "properties": {"value": {"type": ["number", "null"]},
                                                  "unit": {"type": "string"},
                                                  "description": {"type": "string"}}}},
        "contact_ratio": {"type": "number", "minimum": 0},
        "sliding": {"type": "object", "required": ["sigma1", "sigma2", "rms"],
                    "properties": {"sigma1": _EXTREMA, "sigma2": _EXTREMA, "rms": _NUM}},
        "assembly": {
            "type": "object",
            "required": ["frame", "meshing_angle_deg", "shaft_angle_deg", "axes_crossing",
                         "center_distance", "ratio_convention"],
            "properties": {
                "frame": {"type": "string"}, "meshing_angle_deg": _NUM,
                "shaft_angle_deg": _NUM,
                "axes_crossing": {"type": ["array", "null"], "items": _NUM,
                                  "min_items": 3, "max_items": 3},
                "center_distance": {"type": ["number", "null"]},
                "ratio_convention": {
                    "type": "object",
                    "required": ["ratio", "signed_ratio", "driving", "driven", "definition"],
                    "properties": {"ratio": _NUM, "signed_ratio": _NUM,
                                   "driving": {"type": "string"}, "driven": {"type": "string"},
                                   "definition": {"type": "string"}}}}},
        "wheels": {"type": "object", "required": ["driving", "driven"],
                   "properties": {"driving": _WHEEL, "driven": _WHEEL}},
        "stl": {"type": ["object", "null"],
                "required": ["binary", "linear_deflection_mm", "relative_deflection",
                             "angular_deflection_rad", "facet_budget", "wheels"],
                "properties": {"binary": {"type": "boolean", "enum": [True]},
                               "linear_deflection_mm": _NUM, "angular_deflection_rad": _NUM,
                               "relative_deflection": {"type": ["number", "null"]},
                               "facet_budget": {"type": "integer", "minimum": 4},
                               "wheels": {"type": "object", "required": ["driving", "driven"],
                                          "properties": {"driving": _STL_WHEEL,
                                                         "driven": _STL_WHEEL}}}},
        "fcstd": {"type": "object", "required": ["pair_object", "objects"],
                  "properties": {"pair_object": {"type": "string"},
                                 "objects": {"type": "array", "min_items": 1,
                                             "items": {"type": "object",
                                                       "required": ["name", "type", "label"]}}}},
        "3mf": {"type": "object", "required": ["print", "assembly"],
                "properties": {"print": _3MF_FILE, "assembly": _3MF_FILE,
                               "stand": _3MF_FILE}},
        "stand": {"type": "object",
                  "required": ["valid", "solids", "volume_mm3", "wheels", "axes",
                               "shaft_lengths_mm", "bearings", "axis_height_mm",
                               "stand_clearance_mm", "bound_box"],
                  "properties": {
                      "valid": {"type": "boolean"}, "solids": {"type": "integer"},
                      "volume_mm3": _NUM, "axis_height_mm": _NUM, "stand_clearance_mm": _NUM,
                      "wheels": {"type": "object", "required": ["driving", "driven"],
                                 "additional": {"type": "object",
                                                "required": ["least_distance_mm", "angles"]}},
                      "axes": {"type": "object", "required": ["driving", "driven"],
                               "additional": {"type": "object",
                                              "required": ["seats", "max_deviation_mm"]}},
                      "shaft_lengths_mm": {"type": "object", "additional": _NUM},
                      "bearings": {"type": "object", "additional": {"type": "string"}},
                      "bound_box": {"type": "object", "required": ["min", "max"],
                                    "properties": {"min": _VEC3, "max": _VEC3}},
                      "stl": _STL_WHEEL}},
        "checks": {"type": "object"},
        "problems": {"type": "array", "items": {"type": "string"}},
        "files": {"type": "array", "items": _FILE, "min_items": 2},
        "timings_s": {"type": "object", "required": ["total"],
                      "additional": {"type": "number", "minimum": 0}},
    },
}

_PY_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)
    and math.isfinite(v),
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
}


def validate_report(value, schema=None, where: str = "report") -> list:
    """Problems of ``value`` against ``schema`` (default REPORT_SCHEMA), as readable strings;
    an empty list when it conforms."""
    schema = REPORT_SCHEMA if schema is None else schema
    problems = []
    types = schema.get("type")
    if types is not None:
        types = [types] if isinstance(types, str) else list(types)
        if not any(_PY_TYPES[t](value) for t in types):
            return [f"{where}: expected {' or '.join(types)}, got {type(value).__name__} "
                    f"{value!r:.60}"]
    if "enum" in schema and value not in schema["enum"]:
        problems.append(f"{where}: {value!r:.60} not one of {schema['enum']}")
    if "minimum" in schema and _PY_TYPES["number"](value) and value < schema["minimum"]:
        problems.append(f"{where}: {value} < minimum {schema['minimum']}")
    if isinstance(value, dict):
        for key in schema.get("required", ()):
            if key not in value:
                problems.append(f"{where}: missing key {key!r}")
        props = schema.get("properties", {})
        for key, v in value.items():
            sub = props.get(key, schema.get("additional"))
            if sub is not None:
                problems += validate_report(v, sub, f"{where}.{key}")
    if isinstance(value, list):
        if "min_items" in schema and len(value) < schema["min_items"]:
            problems.append(f"{where}: {len(value)} items < {schema['min_items']}")
        if "max_items" in schema and len(value) > schema["max_items"]:
            problems.append(f"{where}: {len(value)} items > {schema['max_items']}")
        if "items" in schema:
            for k, v in enumerate(value):
                problems += validate_report(v, schema["items"], f"{where}[{k}]")
        if schema.get("unit") and all(_PY_TYPES["number"](v) for v in value):
            n = math.sqrt(sum(v * v for v in value))
            if abs(n - 1.0) > 1e-9:
                problems.append(f"{where}: not a unit vector (|v| = {n:.12g})")
    return problems
