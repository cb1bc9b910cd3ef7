"""bundleAdjustOmni(..., lensModel=) from Python: from the division lens convertCamera fits to a Kannala-Brandt lens,
and from perturbed poses, the adjustment in kb recovers the lens well below the division model's error; "auto" leaves
division on these data; a bad model name is named in the error. Synthetic tracks made here with numpy and
cvomni.OmniCamera only (fixed seeds)."""

import numpy as np
import pytest

import cvomni


def _rot(w):
    th = np.linalg.norm(w)
    if th < 1e-15:
        return np.eye(3)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _tracks(cam, frames=10, points=1200, sigma=0.3, seed=3):
    """General motion on a 0.5 m circle (pan, tilt, roll) in an 8 x 3 x 8 m room; track id = point id."""
    rng = np.random.default_rng(seed)
    X = rng.uniform([-4, -1.5, -4], [4, 1.5, 4], size=(points, 3))
    face = rng.integers(0, 6, size=points)
    lim = np.array([4.0, 1.5, 4.0])
    for i in range(points):
        if i % 4:
            X[i, face[i] // 2] = lim[face[i] // 2] * (1 if face[i] % 2 else -1)
    Rs, ts, fid, tid, pix = [], [], [], [], []
    for f in range(frames):
        phi = np.radians(10.0 * f)
        z = np.array([np.sin(phi), 0, np.cos(phi)])
        y = np.array([0.0, 1.0, 0.0])
        R = np.vstack([np.cross(y, z), y, z])
        R = _rot(np.radians([15 * np.sin(0.7 * f), 12 * np.sin(0.5 * f + 0.5), 10 * np.sin(0.4 * f + 1)])) @ R
        t = -R @ (0.5 * z)
        Rs.append(R)
        ts.append(t)
        Xc = X @ R.T + t
        px, ok = cam.raysToPixels(Xc, return_mask=True)
        ok = ok.ravel().astype(bool) & (np.linalg.norm(Xc, axis=1) > 0.3)
        ok &= np.linalg.norm(px - np.asarray(cam.center), axis=1) < cam.radius - 1
        ok &= (px[:, 0] > 1) & (px[:, 1] > 1) & (px[:, 0] < cam.width - 1) & (px[:, 1] < cam.height - 1)
        idx = np.flatnonzero(ok)
        fid.append(np.full(idx.size, f))
        tid.append(idx)
        pix.append(px[idx] + rng.normal(0, sigma, (idx.size, 2)))
    return Rs, ts, np.concatenate(fid), np.concatenate(tid), np.vstack(pix)


def _perturbed(Rs, ts, seed=5):
    rng = np.random.default_rng(seed)
    R2, t2 = [R.copy() for R in Rs], [t.copy() for t in ts]
    for f in range(2, len(Rs)):
        w = rng.normal(size=3)
        C = -Rs[f].T @ ts[f] + rng.normal(0, 0.05, 3)
        R2[f] = _rot(np.radians(1.0) * w / np.linalg.norm(w)) @ Rs[f]
        t2[f] = -R2[f] @ C
    return R2, t2


@pytest.fixture(scope="module")
def kb_data():
    truth = cvomni.OmniCamera.fromModel("kb", [250.0, 250.0, 400.5, 399.5, -0.05, 0.01, 0.0, 0.0], 800, 800,
                                        fov=190.0)
    Rs, ts, fid, tid, pix = _tracks(truth)
    division, fit_err = cvomni.convertCamera(truth, "division")
    R0, t0 = _perturbed(Rs, ts)
    return truth, division, fit_err, R0, t0, fid, tid, pix


def test_kb_recovered_from_the_division_lens(kb_data):
    truth, division, fit_err, R0, t0, fid, tid, pix = kb_data
    assert fit_err > 0.5  # the division model cannot hold this lens
    div = cvomni.bundleAdjustOmni(fid, tid, pix, division, R0, t0, lensModel="division")
    kb = cvomni.bundleAdjustOmni(fid, tid, pix, division, R0, t0, lensModel="kb")
    assert div.camera.model == "division" and kb.camera.model == "kb"
    div_err = cvomni.maxRayAngleBetween(truth, div.camera)
    kb_err = cvomni.maxRayAngleBetween(truth, kb.camera)
    assert div_err > 0.5
    assert kb_err < 0.1 and kb_err < 0.2 * fit_err
    assert kb.finalRms < 0.4 < div.finalRms
    cov = kb.lensParamCovariance
    assert cov.shape == (8, 8) and np.isfinite(cov).all()
    d = np.diag(cov)
    assert (d[[2, 3]] == 0).all() and (d[[0, 1, 4, 5, 6, 7]] > 0).all()  # the principal point held


def test_auto_leaves_division_and_bad_names(kb_data):
    truth, division, fit_err, R0, t0, fid, tid, pix = kb_data
    auto = cvomni.bundleAdjustOmni(fid, tid, pix, division, R0, t0, lensModel="auto")
    assert auto.camera.model != "division"
    assert cvomni.maxRayAngleBetween(truth, auto.camera) < 0.1
    with pytest.raises(ValueError, match="'fisheye'"):
        cvomni.bundleAdjustOmni(fid, tid, pix, division, R0, t0, lensModel="fisheye")
