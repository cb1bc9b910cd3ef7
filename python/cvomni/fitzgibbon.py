"""Fitzgibbon's one-parameter division model (CVPR 2001, reference [6] of Micusik and Pajdla): the baseline.

An image point x (pixels, centred on the view field and divided by its radius) is the homogeneous point

    p = (x, y, 1 + lambda r^2),    r = |x|,

of a perspective camera, i.e. the undistorted point x / (1 + lambda r^2). The epipolar constraint q' F p = 0
of two views becomes the quadratic eigenvalue problem

    (D1 + lambda D2 + lambda^2 D3) f = 0,    f = (F11, F12, F13, F21, ..., F33),

one row per correspondence, solved here with cvomni.polyeig: 9 correspondences give the square (minimal)
problem, more give the least-squares form premultiplied by D1' (Fitzgibbon's section 4). A small RANSAC over
9-point samples finds lambda and F; the focal length f of the (otherwise calibrated) camera follows from F by
making K F K, K = diag(f, f, 1), as close to an essential matrix as possible; then R, t by the usual
decomposition.

The model is projective: p and -p are one point, so it cannot represent rays past 90 degrees from the axis
(and its undistorted image goes to infinity where 1 + lambda r^2 = 0). Correspondences past the prior's
90-degree radius cannot be used and are left out before estimation.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import _cvomni


def design_matrices(x1: np.ndarray, x2: np.ndarray):
    """D1, D2, D3 (N x 9 each) of the QEP for normalised points x1 (view 1, p) and x2 (view 2, q), N x 2."""
    x1 = np.asarray(x1, dtype=np.float64).reshape(-1, 2)
    x2 = np.asarray(x2, dtype=np.float64).reshape(-1, 2)
    if x1.shape != x2.shape:
        raise ValueError(f"fitzgibbon: points of different shapes {x1.shape} and {x2.shape}")
    n = x1.shape[0]
    r1 = np.sum(x1 ** 2, axis=1)
    r2 = np.sum(x2 ** 2, axis=1)
    h1 = np.column_stack([x1, np.ones(n)])
    h2 = np.column_stack([x2, np.ones(n)])
    D1 = (h2[:, :, None] * h1[:, None, :]).reshape(n, 9)
    D2 = np.zeros((n, 9))
    D2[:, 2] = x2[:, 0] * r1
    D2[:, 5] = x2[:, 1] * r1
    D2[:, 6] = r2 * x1[:, 0]
    D2[:, 7] = r2 * x1[:, 1]
    D2[:, 8] = r1 + r2
    D3 = np.zeros((n, 9))
    D3[:, 8] = r1 * r2
    return D1, D2, D3


def _homogeneous(x: np.ndarray, lam: float) -> np.ndarray:
    r2 = np.sum(x ** 2, axis=1)
    return np.column_stack([x, 1.0 + lam * r2])


def _candidates(A0, A1, A2, lam_range):
    vals, vecs = _cvomni.polyeig(A0, A1, A2)
    out = []
    for k, lam in enumerate(vals):
        if not np.isfinite(lam) or abs(lam.imag) > 1e-8 * max(1.0, abs(lam.real)):
            continue
        lam = float(lam.real)
        if not (lam_range[0] <= lam <= lam_range[1]):
            continue
        v = vecs[:, k]
        v = np.real(v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))])))
        F = v.reshape(3, 3)
        nrm = np.linalg.norm(F)
        if nrm == 0 or not np.isfinite(nrm):
            continue
        out.append((lam, F / nrm))
    return out


def solve_minimal(x1, x2, lam_range=(-10.0, 10.0)):
    """All real solutions (lambda, F) of the square QEP of 9 correspondences (polyeig(D1, D2, D3))."""
    D1, D2, D3 = design_matrices(x1, x2)
    if D1.shape[0] != 9:
        raise ValueError(f"fitzgibbon: the minimal problem takes 9 correspondences, got {D1.shape[0]}")
    return _candidates(D1, D2, D3, lam_range)


def solve_least_squares(x1, x2, lam_range=(-10.0, 10.0)):
    """Real solutions (lambda, F) of the least-squares QEP of N >= 9 correspondences, premultiplied by D1'
    (polyeig(D1'D1, D1'D2, D1'D3)), sorted by the algebraic residual |(D1 + lambda D2 + lambda^2 D3) f|."""
    D1, D2, D3 = design_matrices(x1, x2)
    if D1.shape[0] < 9:
        raise ValueError(f"fitzgibbon: at least 9 correspondences are needed, got {D1.shape[0]}")
    cands = _candidates(D1.T @ D1, D1.T @ D2, D1.T @ D3, lam_range)
    res = [np.linalg.norm((D1 + lam * D2 + lam * lam * D3) @ F.ravel()) for lam, F in cands]
    order = np.argsort(res)
    return [cands[k] for k in order]


def _rank2(F):
    U, s, Vt = np.linalg.svd(F)
    s[2] = 0
    return U @ np.diag(s) @ Vt


def sampson(F, p, q):
    """Sampson distance of homogeneous points p (view 1) and q (view 2) to q' F p = 0, in the units of the
    points with third coordinate 1 (the rows of p, q are normalised so)."""
    p = p / p[:, 2:3]
    q = q / q[:, 2:3]
    Fp = p @ F.T
    Ftq = q @ F
    e = np.sum(q * Fp, axis=1)
    den = Fp[:, 0] ** 2 + Fp[:, 1] ** 2 + Ftq[:, 0] ** 2 + Ftq[:, 1] ** 2
    return np.abs(e) / np.sqrt(np.maximum(den, 1e-300))


def _pixel_errors(F, lam, x1, x2, radius_px):
    """Sampson distance converted to distorted pixels through the local magnification of the undistortion,
    d r_u / d r_d = (1 - lambda r^2) / (1 + lambda r^2)^2 (the mean of both points)."""
    r1 = np.sum(x1 ** 2, axis=1)
    r2 = np.sum(x2 ** 2, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = sampson(F, _homogeneous(x1, lam), _homogeneous(x2, lam))
        m1 = (1 - lam * r1) / (1 + lam * r1) ** 2
        m2 = (1 - lam * r2) / (1 + lam * r2) ** 2
        e = d * radius_px / np.maximum(0.5 * (m1 + m2), 1e-6)
    bad = ~np.isfinite(e) | (1 + lam * r1 <= 0) | (1 + lam * r2 <= 0)
    e[bad] = np.inf
    return e


def focal_from_fundamental(F: np.ndarray) -> float:
    """The focal length f (normalised units) for which K F K, K = diag(f, f, 1), is closest to an essential
    matrix: the smallest (s1 - s2) / s1 of its singular values, over f in [0.02, 50] (log grid, then golden
    section)."""
    F = np.asarray(F, dtype=np.float64)

    def cost(logf):
        f = math.exp(logf)
        K = np.diag([f, f, 1.0])
        s = np.linalg.svd(K @ F @ K, compute_uv=False)
        return (s[0] - s[1]) / max(s[0], 1e-300)

    grid = np.linspace(math.log(0.02), math.log(50.0), 200)
    costs = [cost(g) for g in grid]
    k = int(np.argmin(costs))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    g = (math.sqrt(5) - 1) / 2
    c, d = hi - g * (hi - lo), lo + g * (hi - lo)
    for _ in range(60):
        if cost(c) < cost(d):
            hi = d
        else:
            lo = c
        c, d = hi - g * (hi - lo), lo + g * (hi - lo)
    return math.exp(0.5 * (lo + hi))


@dataclasses.dataclass
class DivisionCamera:
    """Fitzgibbon's camera: centre and radius (pixels) of the normalisation, lambda, focal length f (units of
    the radius). theta(r) = atan(r / (f (1 + lambda r^2))) for 1 + lambda r^2 > 0, at most 90 degrees."""

    lam: float
    focal: float
    center: tuple
    radius: float

    def normalise(self, points):
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return (pts - np.asarray(self.center, dtype=np.float64)) / self.radius

    def theta(self, r_px):
        """Angle to the axis (radians) at distance r_px (pixels) from the centre; NaN where the model has no
        ray (1 + lambda r^2 <= 0: the undistorted image is at infinity or beyond)."""
        r = np.asarray(r_px, dtype=np.float64) / self.radius
        z = self.focal * (1.0 + self.lam * r * r)
        with np.errstate(invalid="ignore", divide="ignore"):
            th = np.arctan2(r, z)
        return np.where(z > 0, th, np.nan)

    def pixelsToRays(self, points):
        """Unit rays (front hemisphere, z > 0) of pixels; NaN rows where the model has none."""
        x = self.normalise(points)
        r2 = np.sum(x ** 2, axis=1)
        z = self.focal * (1.0 + self.lam * r2)
        p = np.column_stack([x, z])
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        p[z <= 0] = np.nan
        return p

    def raysToPixels(self, rays):
        """Pixels of rays with z > 0 (the distorted image of the perspective point); NaN otherwise or where
        the division model has no inverse (1 - 4 lambda r_u^2 < 0)."""
        rays = np.asarray(rays, dtype=np.float64).reshape(-1, 3)
        with np.errstate(invalid="ignore", divide="ignore"):
            xu = rays[:, :2] / rays[:, 2:3] * self.focal
            ru = np.linalg.norm(xu, axis=1)
            disc = 1.0 - 4.0 * self.lam * ru * ru
            if abs(self.lam) < 1e-15:
                rd = ru
            else:
                rd = np.where(ru > 0, (1.0 - np.sqrt(disc)) / (2.0 * self.lam * np.maximum(ru, 1e-300)), 0.0)
            s = np.where(ru > 0, rd / np.maximum(ru, 1e-300), 1.0)
            xd = xu * s[:, None]
        out = xd * self.radius + np.asarray(self.center, dtype=np.float64)
        out[(rays[:, 2] <= 0) | ~(disc >= 0)] = np.nan
        return out


@dataclasses.dataclass
class FitzgibbonResult:
    camera: DivisionCamera
    F: np.ndarray          # fundamental matrix of the normalised points (q' F p = 0)
    E: np.ndarray          # K F K, projected to the essential manifold
    R: np.ndarray          # relative rotation X2 = R X1 + t
    t: np.ndarray          # unit translation
    mask: np.ndarray       # (N,) uint8, inliers among the input (0 for the points that could not be used)
    usable: np.ndarray     # (N,) bool, inside the prior's 90-degree radius


def pose_from_essential(E, rays1, rays2):
    """R, t (|t| = 1) of X2 = R X1 + t from E = [t]x R and front-hemisphere rays, the decomposition with
    most points in front of both cameras (midpoint depths)."""
    U, _, Vt = np.linalg.svd(E)
    if np.linalg.det(U) < 0:
        U = -U
    if np.linalg.det(Vt) < 0:
        Vt = -Vt
    W = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    best = None
    for R in (U @ W @ Vt, U @ W.T @ Vt):
        for t in (U[:, 2], -U[:, 2]):
            Rp = rays1 @ R.T
            # d2 q - d1 R p = t in least squares, per correspondence
            a11 = np.sum(Rp * Rp, axis=1)
            a12 = -np.sum(Rp * rays2, axis=1)
            a22 = np.sum(rays2 * rays2, axis=1)
            b1 = -(Rp @ t)
            b2 = rays2 @ t
            det = a11 * a22 - a12 * a12
            with np.errstate(divide="ignore", invalid="ignore"):
                d1 = (a22 * b1 - a12 * b2) / det
                d2 = (a11 * b2 - a12 * b1) / det
            n = int(np.sum((d1 > 0) & (d2 > 0)))
            if best is None or n > best[0]:
                best = (n, R, t)
    return best[1], best[2] / np.linalg.norm(best[2])


def prior_focal(fov: float) -> float:
    """The focal length (radius units) that the field-of-view prior gives at the centre of the view field:
    the equidistant prior theta = theta_m r / R has slope theta_m there, and tan(theta) ~ r / f, so
    f = 1 / theta_m (the same information as the paper's a0 = theta_m / R)."""
    return 1.0 / math.radians(0.5 * fov)


def fitzgibbon_calibrate(points1, points2, center, radius, fov, threshold=1.0, max_iters=500, seed=0,
                         lam_range=(-10.0, 10.0), focal=None) -> FitzgibbonResult:
    """Fitzgibbon's method on two views of a fisheye camera: 9-point QEP RANSAC (threshold in pixels), the
    least-squares QEP on the inliers, the focal length from F (or `focal`, radius units, when given: the focal
    length from F is degenerate when the optical axes are parallel or meet, as in turntable, side and forward
    motion; see prior_focal), then R, t.

    Only correspondences inside the radius where the equidistant prior (theta = (fov / 2) r / radius) puts
    90 degrees can be used: the model has no rays beyond. Raises ValueError when fewer than 9 remain or no
    model is found."""
    p1 = np.asarray(points1, dtype=np.float64).reshape(-1, 2)
    p2 = np.asarray(points2, dtype=np.float64).reshape(-1, 2)
    if p1.shape != p2.shape:
        raise ValueError(f"fitzgibbon: points of different shapes {p1.shape} and {p2.shape}")
    if not (np.all(np.isfinite(p1)) and np.all(np.isfinite(p2))):
        raise ValueError("fitzgibbon: non-finite coordinates")
    if not (radius > 0 and 0 < fov < 360):
        raise ValueError(f"fitzgibbon: bad view field radius={radius} fov={fov}")
    c = np.asarray(center, dtype=np.float64)
    r90 = radius * min(1.0, 90.0 / (0.5 * fov))
    usable = (np.linalg.norm(p1 - c, axis=1) < r90) & (np.linalg.norm(p2 - c, axis=1) < r90)
    idx = np.flatnonzero(usable)
    if idx.size < 9:
        raise ValueError(f"fitzgibbon: {idx.size} correspondences inside the 90-degree radius, 9 needed")
    x1 = (p1[idx] - c) / radius
    x2 = (p2[idx] - c) / radius
    rng = np.random.default_rng(seed)
    best = (-1, None, None)
    n = idx.size
    iters = max_iters
    k = 0
    while k < iters:
        k += 1
        s = rng.choice(n, 9, replace=False)
        try:
            cands = solve_minimal(x1[s], x2[s], lam_range)
        except ValueError:
            continue
        for lam, F in cands:
            F2 = _rank2(F)
            e = _pixel_errors(F2, lam, x1, x2, radius)
            score = int(np.sum(e < threshold))
            if score > best[0]:
                best = (score, lam, F2)
                w9 = (score / n) ** 9
                if w9 >= 1:
                    iters = min(iters, 20)
                elif w9 > 1e-12:  # adaptive: enough samples for 99.9 % confidence of one all-inlier sample
                    it = math.log(1 - 0.999) / math.log1p(-w9)
                    iters = min(max_iters, max(int(math.ceil(it)), 20))
    if best[1] is None:
        raise ValueError("fitzgibbon: no model found")
    lam, F = best[1], best[2]
    inl = _pixel_errors(F, lam, x1, x2, radius) < threshold
    for _ in range(3):  # least squares on the inliers, then re-select
        if inl.sum() < 9:
            break
        sols = solve_least_squares(x1[inl], x2[inl], lam_range)
        if not sols:
            break
        lam_new, F_new = min(sols[:4], key=lambda s: abs(s[0] - lam))
        F_new = _rank2(F_new)
        e = _pixel_errors(F_new, lam_new, x1, x2, radius)
        new_inl = e < threshold
        if new_inl.sum() < inl.sum() * 0.9:
            break
        lam, F, inl = lam_new, F_new, new_inl
    f = focal_from_fundamental(F) if focal is None else float(focal)
    if not (f > 0 and math.isfinite(f)):
        raise ValueError(f"fitzgibbon: bad focal length {f}")
    cam = DivisionCamera(lam=float(lam), focal=float(f), center=(float(c[0]), float(c[1])), radius=float(radius))
    K = np.diag([f, f, 1.0])
    E = K @ F @ K
    U, _, Vt = np.linalg.svd(E)
    E = U @ np.diag([1.0, 1.0, 0.0]) @ Vt
    r1 = cam.pixelsToRays(p1[idx][inl])
    r2 = cam.pixelsToRays(p2[idx][inl])
    ok = np.all(np.isfinite(r1), axis=1) & np.all(np.isfinite(r2), axis=1)
    R, t = pose_from_essential(E, r1[ok], r2[ok])
    mask = np.zeros(p1.shape[0], dtype=np.uint8)
    mask[idx[inl]] = 1
    return FitzgibbonResult(camera=cam, F=F, E=E, R=R, t=t, mask=mask, usable=usable)
