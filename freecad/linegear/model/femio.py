"""Gmsh and CalculiX files for the tooth-bending FEM (numpy and the two programs, no FreeCAD).

``model.fem`` prepares the loaded sector (a B-rep file and its face groups); this module meshes
it and solves it, fast and the same on FreeCAD 0.20, 0.21 and 1.x (FreeCAD 0.20's own chain
needs minutes for the input file of a 20 000-node mesh, and its nodes-by-face search misses the
curved faces' mid-side nodes):

1. ``write_geo`` / ``run_gmsh``: a Gmsh script that merges the B-rep, names the face groups
   (physical surfaces: the fixed bore, the contact patch, the loaded flank and its root) and
   sizes the elements by a **distance field from the contact patch**: ``fine`` within
   ``dist_min`` of it (the loaded tooth's flank and the root below the contact), growing
   linearly to ``coarse`` at ``dist_max``, at most 2π/``CURVATURE`` of any curved face's radius
   (so that no curved second-order element folds over); second-order tetrahedra with their
   mid-side nodes on the geometry, those of a sliver whose curved mid-side nodes would turn
   it inside out moved by Gmsh's high-order optimisation (a tet of the hub's sector of Table 1
   No. 2's driving wheel, issue 16: CalculiX's "nonpositive jacobian"); written as MSH 2.2.
2. ``read_msh``: nodes, the 10-node tetrahedra and, per physical surface, its 6-node
   triangles (a triangle in two groups is listed in both).
3. ``pressure_loads``: consistent nodal forces of a uniform pressure on the patch triangles
   (6-point Gauss rule on the curved triangles, each pushing along its own normal into the
   solid), scaled to the total normal force F_n: Σ p·dA = F_n exactly.
4. ``write_ccx_input`` / ``run_ccx``: the CalculiX deck — nodes, C3D10 elements (Gmsh's node
   order mapped to CalculiX's), the fixed node set, a linear elastic material, one static
   step with the nodal loads; results U and S at the nodes (.frd) and the total reaction at
   the fixed nodes (.dat).
5. ``read_frd`` / ``read_reaction``: those results as arrays.

Units: mm, N, MPa.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass, field, replace
from typing import Dict, Optional, Sequence

import numpy as np

CURVATURE = 12                # elements per 2π of a curved face (Gmsh's size from curvature)
MSH_TET10, MSH_TRI6 = 11, 9   # Gmsh element types
VOLUME_GROUP = 1              # physical volume tag of the solid
# Gmsh's 10-node tetrahedron has its edge nodes on (0,1) (1,2) (2,0) (3,0) (3,2) (3,1),
# CalculiX's C3D10 on (0,1) (1,2) (2,0) (0,3) (1,3) (2,3): the last two swap
GMSH_TO_CCX_TET10 = (0, 1, 2, 3, 4, 5, 6, 7, 9, 8)
TET10_EDGES = ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))      # CalculiX order
# the four linear sub-triangles of a 6-node triangle (corners 0 1 2, edge nodes 3 4 5)
TRI6_SUB = ((0, 3, 5), (3, 1, 4), (5, 4, 2), (3, 4, 5))

# 6-point Gauss rule of degree 4 on the unit triangle (Dunavant), weights summing to 1/2
_A, _B = 0.445948490915965, 0.091576213509771
_GAUSS_POINTS = np.array([[_A, _A], [1 - 2 * _A, _A], [_A, 1 - 2 * _A],
                          [_B, _B], [1 - 2 * _B, _B], [_B, 1 - 2 * _B]])
_GAUSS_WEIGHTS = np.array([0.223381589678011] * 3 + [0.109951743655322] * 3) / 2


class FemError(RuntimeError):
    """Meshing or solving failed (the message says which program and why)."""


@dataclass(frozen=True)
class SizeField:
    """Element sizes [mm]: ``fine`` within ``dist_min`` of the faces ``faces`` (0-based B-rep
    indices), growing to ``coarse`` at ``dist_max``; no faces: ``coarse`` everywhere."""
    fine: float
    coarse: float
    faces: Sequence[int] = ()
    dist_min: float = 0.0
    dist_max: float = 0.0
    curvature: int = CURVATURE


@dataclass
class Mesh:
    """A second-order tetrahedral mesh: node ids and coordinates, tetrahedra (node ids, Gmsh
    order), and per physical-surface tag its 6-node triangles (node ids)."""
    ids: np.ndarray
    xyz: np.ndarray
    tets: np.ndarray
    tris: Dict[int, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        self.index = np.full(int(self.ids.max()) + 1, -1, dtype=int)
        self.index[self.ids] = np.arange(len(self.ids))

    def rows(self, node_ids) -> np.ndarray:
        """Rows of the node arrays for node ids (any shape)."""
        return self.index[np.asarray(node_ids, dtype=int)]

    def nodes_of(self, tag: int) -> np.ndarray:
        """Sorted node ids of physical surface ``tag`` (empty if it has no triangles)."""
        t = self.tris.get(tag)
        return np.unique(t) if t is not None else np.zeros(0, dtype=int)


def gmsh_binary() -> Optional[str]:
    return shutil.which("gmsh")


def ccx_binary() -> Optional[str]:
    return shutil.which("ccx")


# ---------------------------------------------------------------------------------------------
# Gmsh
# ---------------------------------------------------------------------------------------------
def write_geo(path: str, brep: str, groups: Dict[int, Sequence[int]], size: SizeField,
              msh: str, threads: int = 1) -> str:
    """Gmsh script meshing the B-rep file ``brep`` into ``msh``.  ``groups``: physical-surface
    tag -> 0-based face indices of the B-rep (Gmsh numbers its faces in the same order, from
    1).  The option names are those of Gmsh 4.8 (Debian 12), still read by later versions."""
    def ids(faces):
        return ", ".join(str(int(k) + 1) for k in faces)
    lines = [f"// written by LineGear (model.femio)", f"General.NumThreads = {int(threads)};",
             f'Merge "{brep}";']
    for tag, faces in groups.items():
        lines.append(f"Physical Surface({int(tag)}) = {{{ids(faces)}}};")
    lines.append(f"Physical Volume({VOLUME_GROUP}) = {{1}};")
    if size.faces:
        lines += ["Field[1] = Distance;", f"Field[1].FacesList = {{{ids(size.faces)}}};",
                  "Field[1].NumPointsPerCurve = 40;",
                  "Field[2] = Threshold;", "Field[2].InField = 1;",
                  f"Field[2].LcMin = {size.fine!r};", f"Field[2].LcMax = {size.coarse!r};",
                  f"Field[2].DistMin = {size.dist_min!r};",
                  f"Field[2].DistMax = {size.dist_max!r};",
                  "Background Field = 2;",
                  "Mesh.CharacteristicLengthExtendFromBoundary = 0;",
                  "Mesh.CharacteristicLengthFromPoints = 0;"]
    lines += [f"Mesh.CharacteristicLengthMax = {size.coarse!r};",
              f"Mesh.CharacteristicLengthMin = {min(size.fine, size.coarse) * 0.1!r};",
              f"Mesh.CharacteristicLengthFromCurvature = {int(size.curvature)};",
              "Mesh.ElementOrder = 2;", "Mesh.SecondOrderLinear = 0;", "Mesh.Optimize = 1;",
              "Mesh.HighOrderOptimize = 1;",
              "Mesh.MshFileVersion = 2.2;", "Mesh 3;", f'Save "{msh}";', ""]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines))
    return path


def run_gmsh(geo: str, timeout: float = 600.0) -> str:
    """Run Gmsh on a script (its folder as working directory); FemError with its last error
    lines if it fails or writes no mesh."""
    exe = gmsh_binary()
    if exe is None:
        raise FemError("gmsh is not installed (Debian package gmsh)")
    try:
        r = subprocess.run([exe, "-", geo], cwd=os.path.dirname(geo) or None,
                           capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise FemError(f"Gmsh did not finish within {timeout:g} s ({geo})")
    errors = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.startswith("Error")]
    if r.returncode != 0 or errors:
        raise FemError("Gmsh failed: " + ("; ".join(errors[-3:]) or f"exit code {r.returncode}"))
    return r.stdout


GMSH_RETRY_SCALES = (1.0, 0.95, 1.05)    # fine element size × these, tried in turn


def mesh_with_retries(geo: str, brep: str, groups, size: SizeField, msh: str) -> int:
    """Write and run the Gmsh script; where Gmsh's high-order optimisation fails (curved
    second-order tetrahedra it cannot untangle: Table 1 No. 2's driven sector with the
    30 × 13 generated flank grid, 2 elements with a negative Jacobian at the default size,
    none at 0.95 × or 1.05 × it), mesh again with the fine size scaled by
    GMSH_RETRY_SCALES.  Returns the number of meshings; FemError with the last failure."""
    error = None
    for n, scale in enumerate(GMSH_RETRY_SCALES, 1):
        write_geo(geo, brep, groups, replace(size, fine=size.fine * scale), msh, threads=1)
        try:
            run_gmsh(geo)
            return n
        except FemError as e:
            if "Gmsh failed" not in str(e):
                raise                       # not installed, timed out: no retry helps
            error = e
    raise error


def read_msh(path: str) -> Mesh:
    """Nodes, 10-node tetrahedra and the 6-node triangles of each physical surface of an
    ASCII MSH 2.2 file."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    try:
        nodes_txt = text.split("$Nodes\n", 1)[1].split("$EndNodes", 1)[0]
        elems_txt = text.split("$Elements\n", 1)[1].split("$EndElements", 1)[0]
    except IndexError:
        raise FemError(f"{path}: not a Gmsh MSH 2.2 mesh")
    count, body = nodes_txt.split("\n", 1)
    arr = np.array(body.split(), dtype=float).reshape(int(count), 4)
    ids = arr[:, 0].astype(int)
    tets, tris = [], {}
    for line in elems_txt.split("\n")[1:]:
        v = line.split()
        if len(v) < 4:
            continue
        kind, ntags = int(v[1]), int(v[2])
        phys = int(v[3]) if ntags else 0
        nodes = [int(x) for x in v[3 + ntags:]]
        if kind == MSH_TET10 and phys == VOLUME_GROUP:
            tets.append(nodes)
        elif kind == MSH_TRI6:
            tris.setdefault(phys, []).append(nodes)
    if not tets:
        raise FemError(f"{path}: the mesh has no second-order tetrahedra")
    return Mesh(ids, arr[:, 1:], np.array(tets, dtype=int),
                {k: np.array(v, dtype=int) for k, v in tris.items()})


# ---------------------------------------------------------------------------------------------
# loads
# ---------------------------------------------------------------------------------------------
def _tri6_shape(xi, eta):
    """Shape functions of the 6-node triangle and their ξ, η derivatives."""
    z = 1.0 - xi - eta
    N = np.array([z * (2 * z - 1), xi * (2 * xi - 1), eta * (2 * eta - 1),
                  4 * z * xi, 4 * xi * eta, 4 * eta * z])
    dxi = np.array([1 - 4 * z, 4 * xi - 1, 0.0, 4 * (z - xi), 4 * eta, -4 * eta])
    deta = np.array([1 - 4 * z, 0.0, 4 * eta - 1, -4 * xi, 4 * xi, 4 * (z - eta)])
    return N, dxi, deta


def pressure_loads(mesh: Mesh, tris: np.ndarray, total: float, push):
    """(node ids, nodal forces (n, 3), patch area): a uniform pressure on the 6-node triangles
    ``tris`` acting along each surface point's normal, oriented along ``push`` (into the
    solid), its magnitude total/area so that ∫ p dA = ``total``."""
    push = np.asarray(push, dtype=float)
    X = mesh.xyz[mesh.rows(tris)]                        # (T, 6, 3)
    f = np.zeros(X.shape)
    area = 0.0
    for (xi, eta), w in zip(_GAUSS_POINTS, _GAUSS_WEIGHTS):
        N, dxi, deta = _tri6_shape(xi, eta)
        nA = np.cross(np.einsum("k,tkc->tc", dxi, X), np.einsum("k,tkc->tc", deta, X))
        nA *= np.where(nA @ push < 0, -1.0, 1.0)[:, None]    # n dA/dξdη, into the solid
        f += w * N[None, :, None] * nA[:, None, :]
        area += w * float(np.linalg.norm(nA, axis=1).sum())
    if not area > 0:
        raise FemError("the contact patch has no area in the mesh")
    f *= total / area
    nodes, inverse = np.unique(tris.reshape(-1), return_inverse=True)
    forces = np.zeros((len(nodes), 3))
    np.add.at(forces, inverse, f.reshape(-1, 3))
    return nodes, forces, area


# ---------------------------------------------------------------------------------------------
# CalculiX
# ---------------------------------------------------------------------------------------------
def ccx_tets(mesh: Mesh) -> np.ndarray:
    """The tetrahedra in CalculiX's C3D10 node order, checked: every edge node lies near the
    middle of its edge (a wrong order or a folded element is refused)."""
    tets = mesh.tets[:, list(GMSH_TO_CCX_TET10)]
    X = mesh.xyz[mesh.rows(tets)]
    for m, (a, b) in enumerate(TET10_EDGES):
        mid = 0.5 * (X[:, a] + X[:, b])
        off = np.linalg.norm(X[:, 4 + m] - mid, axis=1)
        if np.any(off > 0.45 * np.linalg.norm(X[:, a] - X[:, b], axis=1)):
            raise FemError("second-order tetrahedra with an edge node far off its edge "
                           "(node order, or a curved element folded over)")
    return tets


def write_ccx_input(path: str, mesh: Mesh, fixed: np.ndarray, loads, E: float, nu: float):
    """CalculiX deck: ``fixed`` node ids held in x, y, z; ``loads`` = (node ids, forces).
    Numbers are written with 12 significant digits (CalculiX reads at most 20 characters per
    field)."""
    tets = ccx_tets(mesh)
    nodes, forces = loads
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("** written by LineGear (model.femio): mm, N, MPa\n*NODE, NSET=NALL\n")
        np.savetxt(fh, np.column_stack([mesh.ids, mesh.xyz]), fmt=["%d"] + ["%.12g"] * 3,
                   delimiter=", ")
        fh.write("*ELEMENT, TYPE=C3D10, ELSET=EALL\n")
        np.savetxt(fh, np.column_stack([np.arange(1, len(tets) + 1), tets]), fmt="%d",
                   delimiter=", ")
        fh.write("*NSET, NSET=FIXED\n")
        fixed = np.unique(np.asarray(fixed, dtype=int))
        if not len(fixed):
            raise FemError("no node is fixed")
        for k in range(0, len(fixed), 16):
            fh.write(", ".join(str(int(n)) for n in fixed[k:k + 16]) + "\n")
        fh.write(f"*MATERIAL, NAME=MATERIAL\n*ELASTIC\n{float(E):.12g}, {float(nu):.12g}\n"
                 "*SOLID SECTION, ELSET=EALL, MATERIAL=MATERIAL\n"
                 "*STEP\n*STATIC\n*BOUNDARY\nFIXED, 1, 3, 0.0\n*CLOAD\n")
        rows = [(int(n), d + 1, float(forces[k, d])) for k, n in enumerate(nodes)
                for d in range(3) if forces[k, d] != 0.0]
        fh.write("".join(f"{n}, {d}, {v:.12g}\n" for n, d, v in rows))
        fh.write("*NODE FILE\nU\n*EL FILE\nS\n*NODE PRINT, NSET=FIXED, TOTALS=ONLY\nRF\n"
                 "*END STEP\n")
    return path


def run_ccx(inp: str, threads: int = 2, timeout: float = 900.0) -> str:
    """Run CalculiX on ``inp`` (job name = its stem, in its folder); FemError with its error
    lines on failure."""
    exe = ccx_binary()
    if exe is None:
        raise FemError("ccx is not installed (Debian package calculix-ccx; Debian 13 has none)")
    folder, name = os.path.split(os.path.abspath(inp))
    env = dict(os.environ, OMP_NUM_THREADS=str(int(threads)),
               CCX_NPROC_EQUATION_SOLVER=str(int(threads)))
    try:
        r = subprocess.run([exe, "-i", name[:-4] if name.endswith(".inp") else name],
                           cwd=folder, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        raise FemError(f"CalculiX did not finish within {timeout:g} s ({inp})")
    errors = [ln.strip() for ln in r.stdout.splitlines() if "*ERROR" in ln]
    if r.returncode != 0 or errors:
        raise FemError("CalculiX failed: " + ("; ".join(dict.fromkeys(errors[:3]))
                                              or f"exit code {r.returncode}"))
    return r.stdout


def read_frd(path: str, blocks=("DISP", "STRESS")) -> Dict[str, tuple]:
    """Nodal result blocks of an ASCII .frd file: name -> (node ids, values (n, k))."""
    out = {}
    with open(path, encoding="utf-8", errors="replace") as fh:
        lines = fh.readlines()
    i, n = 0, len(lines)
    while i < n:
        line = lines[i]
        i += 1
        if not line.startswith(" -4"):
            continue
        name = line.split()[1]
        while i < n and lines[i].startswith(" -5"):
            i += 1
        ids, vals = [], []
        while i < n and not lines[i].startswith(" -3"):
            s = lines[i].rstrip("\n")
            if s.startswith(" -1"):
                ids.append(int(s[3:13]))
                vals.append([float(s[13 + 12 * c:25 + 12 * c])
                             for c in range((len(s) - 13) // 12)])
            i += 1
        if name in blocks:
            out[name] = (np.array(ids, dtype=int), np.array(vals, dtype=float))
    missing = [b for b in blocks if b not in out]
    if missing:
        raise FemError(f"{path}: no {', '.join(missing)} results")
    return out


def read_reaction(path: str, nset: str = "FIXED") -> np.ndarray:
    """Total reaction force (fx, fy, fz) of node set ``nset`` from a .dat file."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        text = fh.read()
    found = re.findall(r"total force \(fx,fy,fz\) for set " + re.escape(nset)
                       + r"[^\n]*\n\s*\n?\s*(\S+)\s+(\S+)\s+(\S+)", text, flags=re.IGNORECASE)
    if not found:
        raise FemError(f"{path}: no total reaction of the set {nset}")
    return np.array([float(x) for x in found[-1]])


def von_mises(S: np.ndarray) -> np.ndarray:
    """von Mises stress of (n, 6) stresses sxx syy szz sxy syz szx."""
    sx, sy, sz, txy, tyz, tzx = np.asarray(S, dtype=float).T
    return np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2)
                   + 3.0 * (txy * txy + tyz * tyz + tzx * tzx))


def level_line(mesh: Mesh, tris: np.ndarray, level_of_node: np.ndarray, level: float,
               values: np.ndarray):
    """(points, values) where a field given at the mesh's node rows (``level_of_node``)
    crosses ``level`` on the surface triangles ``tris``, each 6-node triangle taken as its
    four linear sub-triangles; ``values`` (per node row) interpolated there."""
    r = mesh.rows(np.asarray(tris)[:, np.array(TRI6_SUB)].reshape(-1, 3))
    h = level_of_node[r] - level
    P, V = [], []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        ha, hb = h[:, a], h[:, b]
        cross = ha * hb < 0
        s = ha[cross] / (ha[cross] - hb[cross])
        ra, rb = r[cross, a], r[cross, b]
        P.append(mesh.xyz[ra] + s[:, None] * (mesh.xyz[rb] - mesh.xyz[ra]))
        V.append(values[ra] + s * (values[rb] - values[ra]))
    return np.concatenate(P), np.concatenate(V)


@dataclass
class Solution:
    """A solved mesh: displacements and von Mises stress per node row, the stress tensors,
    the applied load (node ids, forces, patch area) and the reaction at the fixed nodes."""
    mesh: Mesh
    u: np.ndarray
    stress: np.ndarray
    vm: np.ndarray
    load_nodes: np.ndarray
    load_forces: np.ndarray
    patch_area: float
    reaction: np.ndarray
    files: Dict[str, str]
    seconds: Dict[str, float]


def nodal(mesh: Mesh, ids: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Values given for node ids, as an array over the mesh's node rows (NaN where absent)."""
    out = np.full((len(mesh.ids),) + values.shape[1:], np.nan)
    out[mesh.rows(ids)] = values
    return out


def solve(brep: str, groups: Dict[int, Sequence[int]], size: SizeField, fixed_tag: int,
          patch_tag: int, force: float, push, E: float, nu: float, folder: str,
          name: str = "sector", threads: int = 2) -> Solution:
    """Mesh the B-rep file ``brep`` (``groups`` as for ``write_geo``), fix the nodes of group
    ``fixed_tag``, put the pressure of total ``force`` [N] pushing along ``push`` on group
    ``patch_tag`` and solve; files in ``folder`` named after ``name``."""
    import time
    files = {k: os.path.join(folder, f"{name}.{k}") for k in ("geo", "msh", "inp", "frd", "dat")}
    seconds = {}
    t0 = time.perf_counter()
    mesh_with_retries(files["geo"], brep, groups, size, files["msh"])
    mesh = read_msh(files["msh"])
    seconds["mesh"] = time.perf_counter() - t0
    if patch_tag not in mesh.tris or fixed_tag not in mesh.tris:
        raise FemError("the mesh lost the contact patch or the fixed faces")
    nodes, forces, area = pressure_loads(mesh, mesh.tris[patch_tag], force, push)
    t1 = time.perf_counter()
    write_ccx_input(files["inp"], mesh, mesh.nodes_of(fixed_tag), (nodes, forces), E, nu)
    seconds["write"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    run_ccx(files["inp"], threads=threads)
    seconds["solve"] = time.perf_counter() - t2
    res = read_frd(files["frd"])
    u = nodal(mesh, *res["DISP"])[:, :3]
    stress = nodal(mesh, *res["STRESS"])[:, :6]
    if np.isnan(u).any() or np.isnan(stress).any():
        raise FemError(f"{files['frd']}: results missing at some nodes")
    return Solution(mesh, u, stress, von_mises(stress), nodes, forces, area,
                    read_reaction(files["dat"]), files, seconds)
