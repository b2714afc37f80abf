"""Generated (conjugate) flanks: the driven flanks as the envelope of the driving flanks.

Pure numpy.  The driving flanks are the paper's arc sweeps Σ11, Σ12 (Eq. 24); the driven
flanks can be the paper's arc sweeps too (``driven_flanks = "swept"``) or the envelope of
the driving flanks over the meshing motion (``"generated"``, docs/math.md §6b).

Why: at a meshing point the two contact curves cross at the angle γ between their tangents
(γ = 0 only where the sliding rate σ is 0).  A driven flank that contains R21 has its normal
perpendicular to the driven tangent α2, the driving flank's normal is perpendicular to α1; two
such flanks with normals that transmit torque (not along x) are tangent only where α1 ∥ α2, and
otherwise cross to first order in γ: rigid teeth interfere near every meshing point (measured
on Table 1 No. 3, γ ≈ 3°: tens of µm).  The envelope of the driving flank is exactly conjugate
to it — no interference, a constant ratio, line contact — at the price that the contact leaves
the paper's curves by about γ·(curvature radius) where σ ≠ 0.

Kinematics (docs/math.md §4): the driving wheel turns by φ about +Z through the origin;
the driven wheel by ψ = −φ/i about u2 through O2.  Per unit dφ the relative velocity of the
driving against the driven material at a point P is

    v12 = ez × P + (1/i)·u2 × (P − O2).

A point P_l of the driving flank (wheel frame) with normal n_l is a contact point at the
angle φ where n·v12 = 0 (the equation of meshing).  With P = Rz(φ)P_l, n = Rz(φ)n_l that is

    f(φ) = n_l·(ez × P_l) + (1/i)·[u2·Rz(φ)(P_l × n_l) − (u2 × O2)·Rz(φ)n_l] = 0,

of the form K0 + Kc·cos φ + Ks·sin φ: solved in closed form.  The driven point is
q = Rz(φ/i)·F2ᵀ·(Rz(φ)P_l − O2) in the driven curve frame (F2: driven frame axes).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .assembly import driven_frame
from .geometry import flank_surface, rot_z
from .params import PairParameters

FD_STEP = 1e-6          # finite-difference step in t and δ for the flank normals
NEWTON_TOL = 1e-12     # rad and mm: a Newton point this close to its target has converged
MODE_GAP = 0.02         # mm: lower local extremes of the instant scan refined within this


def _dot_rz(a, b):
    """a·Rz(φ)b as (constant, cos φ, sin φ) coefficients (a, b: (..., 3))."""
    const = a[..., 2] * b[..., 2]
    cos = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
    sin = a[..., 1] * b[..., 0] - a[..., 0] * b[..., 1]
    return const, cos, sin


def driving_profile_point(p: PairParameters, which: int, t, delta, with_dd: bool = False):
    """Point of the driving flank Σ1w at (t, δ) — Eq. 24 for δ up to the tip; beyond the tip
    (δ > δ_tip) its tangent continuation (a straight line tangent to the arc at the tip edge,
    arc length r per unit δ).  The continuation is virtual: it generates the driven flank below
    the depth the driving tip reaches, so that the driven tooth clears everything the real
    tooth (which lies inside the virtual one) sweeps.  ``with_dd``: also (∂/∂t, ∂/∂δ), both
    analytic."""
    w = p.driving
    r, phi = p.r, p.profile_angle
    t, delta = np.broadcast_arrays(np.asarray(t, float), np.asarray(delta, float))
    st, ct = math.sin(w.theta), math.cos(w.theta)
    cos_t, sin_t = np.cos(t), np.sin(t)
    k = w.k
    mp = w.m + w.n * t * st
    v = np.sqrt(mp * mp + w.n * w.n)
    # frame of docs/math.md §3: g, c, x and kv = (n·c − m'·g)/v
    gx, gy, gz = k * st * cos_t, st * sin_t, -ct
    cx, cy = -k * sin_t, cos_t
    xx, xy, xz = -k * ct * cos_t, -ct * sin_t, -st
    kx = (w.n * cx - mp * gx) / v
    ky = (w.n * cy - mp * gy) / v
    kz = (-mp * gz) / v
    sgn = 1.0 if which == 1 else -1.0
    d_tip = p.tip_delta
    dc = np.minimum(delta, d_tip)
    beyond = np.maximum(delta - d_tip, 0.0)
    a_x = r * (math.sin(phi) + np.sin(dc)) + beyond * r * math.cos(d_tip)      # along x
    a_k = sgn * r * (math.cos(phi) + np.cos(dc)) - beyond * sgn * r * math.sin(d_tip)
    P = np.stack([k * mp * cos_t + a_x * xx + a_k * kx,
                  mp * sin_t + a_x * xy + a_k * ky,
                  -w.n * t * ct + a_x * xz + a_k * kz], axis=-1)            # Eq. 9, 20, 24
    if which == 2:
        P = P @ _SECOND(p).T
    if not with_dd:
        return P
    on = delta < d_tip
    b_x = r * np.where(on, np.cos(dc), math.cos(d_tip))
    b_k = -sgn * r * np.where(on, np.sin(dc), math.sin(d_tip))
    D = np.stack([b_x * xx + b_k * kx, b_x * xy + b_k * ky, b_x * xz + b_k * kz], axis=-1)
    # ∂/∂t: the frame turns with t (g, c, x of §3), m' = n·sin θ, v' = m'·m/v
    dmp = w.n * st
    dv = dmp * mp / v
    dgx, dgy = -k * st * sin_t, st * cos_t
    dcx, dcy = -k * cos_t, -sin_t
    dkx = (w.n * dcx - dmp * gx - mp * dgx) / v - kx * dv / v
    dky = (w.n * dcy - dmp * gy - mp * dgy) / v - ky * dv / v
    dkz = (-dmp * gz) / v - kz * dv / v
    T = np.stack([k * (dmp * cos_t - mp * sin_t) + a_x * k * ct * sin_t + a_k * dkx,
                  dmp * sin_t + mp * cos_t - a_x * ct * cos_t + a_k * dky,
                  -w.n * ct + a_k * dkz], axis=-1)
    if which == 2:
        D = D @ _SECOND(p).T
        T = T @ _SECOND(p).T
    return P, T, D


def _SECOND(p):
    """Rot(k1·φ1FR): Σ12 is Σ11's construction with −kv, turned by k1·φ1FR (Eq. 24)."""
    return rot_z(p.driving.k * p.phi1FR)


def driving_profile_normal(p: PairParameters, which: int, t, delta) -> np.ndarray:
    """Unit normal of the (continued) driving flank at (t, δ), pointing out of the tooth."""
    h = FD_STEP
    pt = (driving_profile_point(p, which, t + h, delta)
          - driving_profile_point(p, which, t - h, delta)) / (2 * h)
    pd = (driving_profile_point(p, which, t, delta + h)
          - driving_profile_point(p, which, t, delta - h)) / (2 * h)
    n = np.cross(pt, pd)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    # out of the tooth: away from the arc centre (the centre lies inside the tooth);
    # Σ(δ) − Σ(δ − π) = 2r·(sin δ·x ± cos δ·kv) points from the centre through Σ(δ)
    d_ref = np.minimum(np.asarray(delta, float), p.tip_delta)
    out = (flank_surface(p.driving, t, d_ref, p.r, p.profile_angle, which)
           - flank_surface(p.driving, t, d_ref - math.pi, p.r, p.profile_angle, which))
    sign = np.sign(np.einsum("...k,...k->...", n, out))
    return n * sign[..., None]


def nominal_angle(p: PairParameters, which: int, t):
    """Driving angle φ at which the driving contact curve R1w meets the meshing line at t:
    φ = t for R11, φ = t + φ1FR for R12 (docs/math.md §4)."""
    return np.asarray(t, float) + (0.0 if which == 1 else p.phi1FR)


class Conjugate(NamedTuple):
    q: np.ndarray          # driven-frame points, (..., 3)
    phi: np.ndarray        # driving angle of contact
    residual: np.ndarray   # |K0| − R > 0: the point never meets the meshing condition


def contact_angle(p: PairParameters, P_l, n_l, phi_nominal):
    """Driving angle φ (nearest ``phi_nominal``) at which the driving point P_l with normal n_l
    satisfies the equation of meshing n·v12 = 0; and the residual (> 0 where it never does)."""
    f2 = driven_frame(p)
    u2, O2 = f2.axis, f2.origin
    ez = np.array([0.0, 0.0, 1.0])
    k0 = np.einsum("...k,...k->...", n_l, np.cross(ez, P_l))
    a_c, a_cos, a_sin = _dot_rz(np.broadcast_to(u2, P_l.shape), np.cross(P_l, n_l))
    w = np.cross(u2, O2)
    b_c, b_cos, b_sin = _dot_rz(np.broadcast_to(w, n_l.shape), n_l)
    K0 = k0 + (a_c - b_c) / p.i
    Kc = (a_cos - b_cos) / p.i
    Ks = (a_sin - b_sin) / p.i
    R = np.hypot(Kc, Ks)
    alpha = np.arctan2(Ks, Kc)
    ratio = np.clip(-K0 / np.where(R > 0, R, 1.0), -1.0, 1.0)
    base = np.arccos(ratio)
    best = None
    for root in (alpha + base, alpha - base):
        root = root + 2 * math.pi * np.round((phi_nominal - root) / (2 * math.pi))
        best = root if best is None else np.where(np.abs(root - phi_nominal)
                                                  < np.abs(best - phi_nominal), root, best)
    return best, np.abs(K0) - R


def to_driven(p: PairParameters, P_assembly, phi):
    """Assembly point P at driving angle φ → driven curve frame (driven turned by −φ/i)."""
    f2 = driven_frame(p)
    local = (np.asarray(P_assembly) - f2.origin) @ f2.rotation          # F2ᵀ(P − O2)
    phi = np.asarray(phi, float)
    c, s = np.cos(phi / p.i), np.sin(phi / p.i)                         # Rz(+φ/i)
    x, y = local[..., 0], local[..., 1]
    return np.stack([c * x - s * y, s * x + c * y, local[..., 2]], axis=-1)


def generated_flank(p: PairParameters, which: int, t, delta) -> Conjugate:
    """The driven flank generated by the driving flank Σ1w at driving parameters (t, δ):
    points in the driven curve frame, on the driven tooth that meshes with driving tooth 0
    near the meshing line.  For ``which = 1`` that tooth's flank runs along R21; for
    ``which = 2`` along R22 = Rot(k2·φ2FR)·R21 (the next driven tooth)."""
    t, delta = np.broadcast_arrays(np.asarray(t, float), np.asarray(delta, float))
    P_l = driving_profile_point(p, which, t, delta)
    n_l = driving_profile_normal(p, which, t, delta)
    phi, residual = contact_angle(p, P_l, n_l, nominal_angle(p, which, t))
    c, s = np.cos(phi), np.sin(phi)
    P = np.stack([c * P_l[..., 0] - s * P_l[..., 1], s * P_l[..., 0] + c * P_l[..., 1],
                  P_l[..., 2]], axis=-1)
    return Conjugate(to_driven(p, P, phi), phi, residual)


def driven_tooth_flank(p: PairParameters, which: int, t, delta) -> np.ndarray:
    """Flank ``which`` of driven tooth 0 (material on the +g side of R21, docs/math.md §3
    correction): flank 1 along R21, flank 2 along Rot(−k2·φ2FR)·R21 — generated points
    (driving parameters t, δ), thinned by the backlash (each flank turned by half of it)."""
    q = generated_flank(p, which, t, delta).q
    return q @ driven_flank_turn(p, which).T


def driven_flank_turn(p: PairParameters, which: int) -> np.ndarray:
    """Rotation taking a generated flank to the flank of driven tooth 0: flank 2 comes from the
    next tooth (turned back by one pitch, −k2·2π/N2); the backlash β thins the tooth, each
    flank turned by β/2 into it (flank 1 by −k2·β/2, flank 2 by +k2·β/2)."""
    w = p.driven
    half = 0.5 * p.backlash_angle
    angle = -half if which == 1 else half - 2 * math.pi / w.N
    return rot_z(w.k * angle)


# ---------------------------------------------------------------------------------------------
# generated by sections: the boundary of the space the driving tooth sweeps
# ---------------------------------------------------------------------------------------------
def halfplane_coords(w, q):
    """(u, h) of driven-frame points in their axial half-plane: u along the pitch-cone
    generatrix (u = n2·t2 on the contact curve R21), h the height above the pitch cone."""
    rho = np.hypot(q[..., 0], q[..., 1])
    st, ct = math.sin(w.theta), math.cos(w.theta)
    return (rho - w.m) * st - q[..., 2] * ct, (rho - w.m) * ct + q[..., 2] * st


def halfplane_point(w, theta, u, h):
    """Driven-frame point at azimuth θ with half-plane coordinates (u, h)."""
    st, ct = math.sin(w.theta), math.cos(w.theta)
    rho = w.m + u * st + h * ct
    z = -u * ct + h * st
    theta, rho, z = np.broadcast_arrays(theta, rho, z)
    return np.stack([rho * np.cos(theta), rho * np.sin(theta), z], axis=-1)


def _placed_in_driven(p, which, phi, t, delta, with_dd=False):
    """Driving flank point (t, δ) placed at the instant φ, in the driven curve frame (driven
    turned by −φ/i): its components (x, y, z); ``with_dd`` also those of ∂/∂t and ∂/∂δ.
    Component arrays, not stacked vectors: this runs inside every Newton step."""
    out = driving_profile_point(p, which, t, delta, with_dd)
    f2 = driven_frame(p)
    R, O = f2.rotation, f2.origin
    c, s = np.cos(phi), np.sin(phi)
    c2, s2 = np.cos(phi / p.i), np.sin(phi / p.i)
    parts = []
    for m, v in enumerate(out if with_dd else (out,)):
        x = c * v[..., 0] - s * v[..., 1]              # Rz(φ)
        y = s * v[..., 0] + c * v[..., 1]
        z = v[..., 2]
        if m == 0:                # the map is affine: directions without the translation
            x, y, z = x - O[0], y - O[1], z - O[2]
        lx = R[0, 0] * x + R[1, 0] * y + R[2, 0] * z    # F2ᵀ(·)
        ly = R[0, 1] * x + R[1, 1] * y + R[2, 1] * z
        lz = R[0, 2] * x + R[1, 2] * y + R[2, 2] * z
        parts.append((c2 * lx - s2 * ly, s2 * lx + c2 * ly, lz))   # Rz(+φ/i)
    return parts


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def generating_deltas(p: PairParameters):
    """(δ_deep, δ_top): the δ range of the (continued) driving flank that can reach the driven
    tooth — from the depth the driven tip reaches (addendum plus a margin) below the driving
    pitch cone to the height of the driven root (dedendum plus a margin) above it, on the
    tangent continuation beyond the driving tip."""
    r, phi = p.r, p.profile_angle
    reach = min(1.0, (p.addendum + 0.25 * r) / r - math.sin(phi))
    d_deep = math.pi - math.asin(max(-1.0, reach))
    beta = p.tip_delta - math.pi
    extra = max(0.0, p.depth + 0.25 * r - p.addendum) / (r * max(math.cos(beta), 1e-3))
    return d_deep, p.tip_delta + extra


def _delta_guess(p, h):
    """δ of the driving flank at driving depth h (= driven height above its pitch cone at the
    meshing line): on the arc r·(sin φ + sin δ) = h, beyond the tip on the continuation."""
    r, phi = p.r, p.profile_angle
    s = np.clip(np.asarray(h, float) / r - math.sin(phi), -1.0, 1.0)
    on_arc = math.pi - np.arcsin(s)
    beta = p.tip_delta - math.pi
    beyond = p.tip_delta + (-np.asarray(h, float) - p.addendum) / (r * max(math.cos(beta), 1e-3))
    return np.where(-np.asarray(h, float) > p.addendum, beyond, on_arc)


def _solve_on_flank(p, which, phi, theta, h, t, d, iters=6):
    """Point of the driving flank ``which`` (placed at the instants φ) with driven azimuth θ
    and driven height h: 2-D Newton in (t, δ) from (t, d), at most ``iters`` steps; a point
    stops once its residual is below NEWTON_TOL (most converge in two or three steps from a
    neighbour's solution, so the rest iterate alone).  Returns u, t, δ and a flag."""
    w2 = p.driven
    st2, ct2 = math.sin(w2.theta), math.cos(w2.theta)
    shape = np.broadcast(phi, theta, h, t, d).shape
    phi, theta, h = (np.broadcast_to(np.asarray(x, float), shape).ravel() for x in (phi, theta, h))
    t, d = (np.array(np.broadcast_to(np.asarray(x, float), shape)).ravel() for x in (t, d))
    a_out, b_out, u_out = (np.full(t.size, np.nan) for _ in range(3))

    def resid(k, tt, dd, deriv):
        out = _placed_in_driven(p, which, phi[k], tt, dd, deriv)
        x, y, z = out[0]
        rho = np.hypot(x, y)
        u = (rho - w2.m) * st2 - z * ct2
        hh = (rho - w2.m) * ct2 + z * st2
        a = _wrap(np.arctan2(y, x) - theta[k])
        if not deriv:
            return a, hh - h[k], u, None
        # ∂(azimuth, height)/∂(t, δ) from ∂q/∂t, ∂q/∂δ
        jac = []
        for qx, qy, qz in out[1:]:
            jac.append((x * qy - y * qx) / (rho * rho))
            jac.append(ct2 * (x * qx + y * qy) / rho + st2 * qz)
        return a, hh - h[k], u, jac
    act = np.arange(t.size)
    for it in range(iters + 1):
        last = it == iters
        a0, b0, u, jac = resid(act, t[act], d[act], not last)
        done = (np.abs(a0) < NEWTON_TOL) & (np.abs(b0) < NEWTON_TOL) if not last \
            else np.ones(act.size, bool)
        k = act[done]
        a_out[k], b_out[k], u_out[k] = a0[done], b0[done], u[done]
        if last or done.all():
            break
        go = ~done
        act, a0, b0 = act[go], a0[go], b0[go]
        j11, j21, j12, j22 = (j[go] for j in jac)
        det = j11 * j22 - j12 * j21
        ok = np.abs(det) > 1e-14
        det = np.where(ok, det, 1.0)
        dt = np.where(ok, -(j22 * a0 - j12 * b0) / det, 0.0)
        dd = np.where(ok, -(-j21 * a0 + j11 * b0) / det, 0.0)
        t[act] += np.clip(dt, -0.3, 0.3)
        d[act] += np.clip(dd, -0.3, 0.3)
    lo, hi = generating_deltas(p)
    good = (np.abs(a_out) < 1e-9) & (np.abs(b_out) < 1e-9) & (d >= lo - 1e-9) & (d <= hi + 1e-9)
    u_out = np.where(good, u_out, np.nan)
    return u_out.reshape(shape), t.reshape(shape), d.reshape(shape), good.reshape(shape)


def _instant_scan(p, which, th, hh, phis, iters=7, guess=None, with_td=False):
    """sign·u of the driving flank at the driven (θ, h) for every instant in ``phis`` (an
    array broadcasting against th[..., None]): shape th.shape + (M,).  ``guess``: (t, δ) of
    th's shape to start Newton from (a nearby instant's solution)."""
    sign = 1.0 if which == 1 else -1.0
    offset = 0.0 if which == 1 else p.phi1FR
    T, H = th[..., None], hh[..., None]
    T, H, PH = np.broadcast_arrays(T, H, phis)
    t_line = PH - offset
    if guess is None:
        t0, d0 = t_line, _delta_guess(p, H)
    else:
        t0 = np.broadcast_to(guess[0][..., None], PH.shape)
        d0 = np.broadcast_to(guess[1][..., None], PH.shape)
    u, t, d, good = _solve_on_flank(p, which, PH, T, H, t0, d0, iters=iters)
    # only the part of driving tooth 0 that passes through this driven space: its parameter
    # within half a turn of the contact curve's, u within a space width of the contact curve
    near = (np.abs(t - t_line) < 0.5 * math.pi) & \
        (np.abs(u - contact_u(p, which, T)) < 0.5 * p.s2)
    vals = np.where(good & near, sign * u, -np.inf)
    return (vals, t, d) if with_td else vals


def contact_u(p: PairParameters, which: int, theta):
    """u of the driven contact curve in the half-plane at azimuth θ: R21 (t2 = θ) for flank 1,
    R22 = Rot(k2·φ2FR)·R21 (t2 = θ − φ2FR) for flank 2 (Eq. 9, 16)."""
    return p.driven.n * (np.asarray(theta, float) - (0.0 if which == 1 else p.phi2FR))


def flank_azimuths(p: PairParameters, which: int, extra: float = 0.0):
    """Azimuth range of the driven contact curve R2w over the ring (the meshing range extended
    by the body margin and ``extra`` along the generatrix)."""
    w = p.driven
    a = (p.margin + extra) / w.n
    shift = 0.0 if which == 1 else p.phi2FR
    return w.t_start - a + shift, w.t_end + a + shift


def _best_instant(p, which, th, hh, centre, half, points, rounds):
    """Zoomed scans of the instant of largest sign·u around ``centre`` (± half, ``points``
    instants, ``rounds`` times, each time around the best one at a quarter of the window),
    then a parabola through the best three.  Returns (value, instant)."""
    best = np.full(th.shape, -np.inf)
    guess = None
    for r in range(rounds):
        offs = np.linspace(-half, half, points)
        phis = centre[..., None] + offs
        # the first round from the meshing-line guess, the finer ones from the best point
        vals, t, d = _instant_scan(p, which, th, hh, phis, iters=7 if guess is None else 4,
                                   guess=guess, with_td=True)
        k = np.argmax(vals, axis=-1)
        new = np.take_along_axis(vals, k[..., None], -1)[..., 0]
        take = new >= best
        best = np.where(take, new, best)
        centre = np.where(take, np.take_along_axis(phis, k[..., None], -1)[..., 0], centre)
        tk = np.take_along_axis(t, k[..., None], -1)[..., 0]
        dk = np.take_along_axis(d, k[..., None], -1)[..., 0]
        guess = (tk, dk) if guess is None else (np.where(take, tk, guess[0]),
                                                np.where(take, dk, guess[1]))
        half = 2.0 * (offs[1] - offs[0])
    step = 0.25 * half
    vals = _instant_scan(p, which, th, hh, centre[..., None] + np.array([-step, 0.0, step]),
                         iters=4, guess=guess)
    a, b, c = vals[..., 0], vals[..., 1], vals[..., 2]
    fin = np.isfinite(a) & np.isfinite(b) & np.isfinite(c)
    a, b, c = np.where(fin, a, 0.0), np.where(fin, b, -np.inf), np.where(fin, c, 0.0)
    with np.errstate(invalid="ignore"):
        curv = np.where(fin, a - 2 * b + c, 0.0)
    smooth = fin & (curv < 0)
    denom = np.where(smooth, curv, -1.0)
    a, c = np.where(smooth, a, 0.0), np.where(smooth, c, 0.0)
    shift = np.clip(np.where(smooth, 0.5 * (a - c) / denom, 0.0), -1.0, 1.0)
    peak = np.where(smooth, b - 0.25 * (a - c) * shift, -np.inf)
    take = peak > best
    return np.where(take, peak, best), np.where(take, centre + shift * step, centre)


def swept_flank(p: PairParameters, which: int, thetas, heights, span: float = 0.8,
                coarse: int = 41, modes: int = 2):
    """Driven flank along R2w generated as the boundary of the space the driving tooth sweeps.

    In the driven half-plane at azimuth θ and at the height h above the driven pitch cone: the
    generatrix coordinate u of the driving flank ``which`` (continued beyond its tip) at the
    instant φ; its largest value over the motion (flank 1: the driving material lies at
    smaller u) or smallest (flank 2) is the driven flank.  Every (θ, h) scans i·θ ± span
    (widened while the best instant lies at an end; the boundary can switch between several
    local extremes, so the whole window is scanned), then zoomed scans around the best
    instant.  Returns (U, Phi) of shape (len(thetas), len(heights)); NaN where the driving
    tooth never reaches that point."""
    th, hh = np.meshgrid(np.asarray(thetas, float), np.asarray(heights, float), indexing="ij")
    return swept_points(p, which, th, hh, span, coarse, modes)


def swept_points(p: PairParameters, which: int, th, hh, span: float = 0.8, coarse: int = 41,
                 modes: int = 2):
    """``swept_flank`` at the points (th[k], hh[k]) of two arrays of one shape."""
    th, hh = np.broadcast_arrays(np.asarray(th, float), np.asarray(hh, float))
    sign = 1.0 if which == 1 else -1.0
    while True:
        offs = np.linspace(-span, span, coarse)
        phis = p.i * th[..., None] + offs
        vals = _instant_scan(p, which, th, hh, phis)
        k = np.argmax(vals, axis=-1)
        found = np.isfinite(np.take_along_axis(vals, k[..., None], -1)[..., 0])
        if not (found & ((k == 0) | (k == coarse - 1))).any() or span > 3.0:
            break
        span *= 1.6
    # the boundary can switch between local extremes of nearly equal height: refine the
    # best ``modes`` local maxima of the scan and keep the highest
    left = np.concatenate([np.full(vals.shape[:-1] + (1,), -np.inf), vals[..., :-1]], -1)
    right = np.concatenate([vals[..., 1:], np.full(vals.shape[:-1] + (1,), -np.inf)], -1)
    peaks = np.where((vals >= left) & (vals >= right) & np.isfinite(vals), vals, -np.inf)
    order = np.argsort(-peaks, axis=-1)[..., :modes]
    best = np.full(th.shape, -np.inf)
    inst = np.full(th.shape, np.nan)
    top = np.take_along_axis(peaks, order[..., :1], -1)[..., 0]
    for m in range(order.shape[-1]):
        km = order[..., m]
        value = np.take_along_axis(peaks, km[..., None], -1)[..., 0]
        # a lower local maximum is refined only where it might win: within MODE_GAP of the
        # best one's scanned value (refining gains at most about that much)
        have = np.isfinite(value) & (value >= top - MODE_GAP) if m else np.isfinite(value)
        if not have.any():
            break
        centre = np.take_along_axis(phis, km[..., None], -1)[..., 0]
        b, i_ = _best_instant(p, which, th[have], hh[have], centre[have],
                              offs[1] - offs[0], 9, 4)
        sub_b, sub_i = np.full(th.shape, -np.inf), np.full(th.shape, np.nan)
        sub_b[have], sub_i[have] = b, i_
        take = have & (sub_b > best)
        best = np.where(take, sub_b, best)
        inst = np.where(take, sub_i, inst)
    U = np.where(found & np.isfinite(best), sign * best, np.nan)
    return U, np.where(np.isfinite(U), inst, np.nan)


def swept_near(p: PairParameters, which: int, th, hh, centres, half: float = 0.08):
    """The swept boundary at the points (th, hh) when instants near it are known (e.g. those of
    neighbouring points): ``centres`` of shape th.shape + (C,) (NaN for none); each is refined
    by zoomed scans over ± half and the best kept.  Much cheaper than ``swept_points``."""
    th, hh = np.broadcast_arrays(np.asarray(th, float), np.asarray(hh, float))
    sign = 1.0 if which == 1 else -1.0
    best = np.full(th.shape, -np.inf)
    inst = np.full(th.shape, np.nan)
    centres = np.array(centres, float)
    for c in range(1, centres.shape[-1]):       # one refinement per cluster of instants
        for k in range(c):
            near = np.abs(centres[..., c] - centres[..., k]) < 0.5 * half
            centres[..., c] = np.where(near, np.nan, centres[..., c])
    # every (point, instant) pair refined in one call, the best kept per point
    have = np.isfinite(centres)
    if have.any():
        point = np.broadcast_to(np.arange(th.size).reshape(th.shape)[..., None],
                                centres.shape)[have]
        b, i_ = _best_instant(p, which, th.ravel()[point], hh.ravel()[point], centres[have],
                              half, 9, 3)
        flat_b, flat_i = best.ravel(), inst.ravel()
        order = np.argsort(b, kind="stable")     # ascending: the best written last
        flat_b[point[order]] = b[order]
        flat_i[point[order]] = i_[order]
        best, inst = flat_b.reshape(th.shape), flat_i.reshape(th.shape)
    U = np.where(np.isfinite(best), sign * best, np.nan)
    return U, inst


def _bilinear(xs, ys, z, x, y):
    """Bilinear interpolation of z on the grid (xs, ys) at (x, y) (clamped to the grid)."""
    i = np.clip(np.searchsorted(xs, x) - 1, 0, len(xs) - 2)
    j = np.clip(np.searchsorted(ys, y) - 1, 0, len(ys) - 2)
    fx = np.clip((x - xs[i]) / (xs[i + 1] - xs[i]), 0.0, 1.0)
    fy = np.clip((y - ys[j]) / (ys[j + 1] - ys[j]), 0.0, 1.0)
    return ((1 - fx) * (1 - fy) * z[i, j] + fx * (1 - fy) * z[i + 1, j]
            + (1 - fx) * fy * z[i, j + 1] + fx * fy * z[i + 1, j + 1])
