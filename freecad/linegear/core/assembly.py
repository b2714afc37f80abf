"""Both wheels in one fixed assembly frame (line-gear-math.md §4).

The driving axis is +Z through the driving curve-frame origin.  The driven curve frame o2'
(the paper's shifted frame, Eq. 7–8) sits at O2 with axes (ex, ey, u2).  The driving wheel
turns by φ about +Z, the driven wheel by −φ/i about u2 through O2.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .geometry import rot_z
from .params import PairParameters


class Placement(NamedTuple):
    """Rigid motion p_assembly = origin + rotation @ p_local."""
    origin: np.ndarray     # (3,)
    rotation: np.ndarray   # (3, 3), columns are the local axes in the assembly frame

    def apply(self, p: np.ndarray) -> np.ndarray:
        return np.asarray(p, dtype=float) @ self.rotation.T + self.origin

    @property
    def axis(self) -> np.ndarray:
        return self.rotation[:, 2]

    def matrix(self) -> np.ndarray:
        """4×4 homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.origin
        return m


def driven_frame(p: PairParameters) -> Placement:
    """Driven curve frame o2' at driven rotation 0 (Eq. 2, 7, 8)."""
    c, s = math.cos(p.theta0), math.sin(p.theta0)
    origin = np.array([-p.m1 - p.m2 * c, 0.0, p.m2 * s])
    axes = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]).T   # columns ex, ey, u2
    return Placement(origin, axes)


def driving_placement(p: PairParameters, phi: float) -> Placement:
    """Driving wheel turned by φ about +Z."""
    return Placement(np.zeros(3), rot_z(phi))


def driven_placement(p: PairParameters, phi: float) -> Placement:
    """Driven wheel turned by −φ/i about its axis u2 through O2."""
    f = driven_frame(p)
    return Placement(f.origin, f.rotation @ rot_z(-phi / p.i))


def axes_crossing(p: PairParameters):
    """Point where the axes cross (0 < θ0 < π), or None for parallel axes (θ0 = 0)."""
    s = math.sin(p.theta0)
    if abs(s) < 1e-12:
        return None
    return np.array([0.0, 0.0, p.m1 * math.cos(p.theta0) / s + p.m2 / s])


def meshing_point(p: PairParameters, t) -> np.ndarray:
    """Point of the straight meshing line at driving parameter t: (−m'_1(t), 0, −n1·t·cos θ1)."""
    t = np.asarray(t, dtype=float)
    return np.stack([-p.driving.m_prime(t), 0.0 * t, -p.n1 * t * math.cos(p.theta1)], axis=-1)
