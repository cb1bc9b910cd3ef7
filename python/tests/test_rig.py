"""cvomni.calibrateRig on a synthetic back-to-back pair of 200-degree lenses (the geometry written again here with
numpy): the lenses, the extrinsic, the keyword options, and the errors of bad input."""

import numpy as np
import pytest

import cvomni


def rotation_y(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def rotation(w):
    th = np.linalg.norm(w)
    if th == 0:
        return np.eye(3)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def angle_deg(R):
    return np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


def dual_rig(frames=3, points=1000, sigma=0.3, seed=3):
    """Two 200-degree division lenses back to back, 0.03 m apart, in a room of points; camera 0 is the rig frame:
    camera 1 is turned by 180 degrees about y and sits 0.03 m behind camera 0."""
    rng = np.random.default_rng(seed)
    size, radius = 640, 300.0
    R_m = radius / 1000.0
    truth, views = [], []
    for c in range(2):
        centre = (320.0 + 2 * c, 319.0 - c)
        lens = cvomni.OmniCamera.fromFieldOfView(centre, radius, 200.0, -0.1 / R_m**2)
        lens.width = lens.height = size
        view = cvomni.OmniCamera.fromViewField(centre, radius, 200.0)
        view.width = view.height = size
        truth.append(lens)
        views.append(view)
    R_cr = [np.eye(3), rotation_y(180)]
    C_c = [np.zeros(3), np.array([0.0, 0.0, -0.03])]  # centres in the rig (camera 0's frame)
    X = rng.uniform([-4, -1.5, -4], [4, 1.5, 4], size=(points, 3))
    face = rng.integers(0, 6, size=points)
    lim = np.array([4.0, 1.5, 4.0])
    for i in range(points):
        if i % 4:
            X[i, face[i] // 2] = lim[face[i] // 2] * (1 if face[i] % 2 else -1)
    R_rw, C_w = [], []
    for f in range(frames):
        R_rw.append(rotation(np.radians([6 * np.sin(f + 0.3), 25 * f, 5 * np.cos(f)])))
        C_w.append(np.array([0.3 * f, 0.05 * np.sin(f), 0.1 * f]))
    seen = {}
    for f in range(frames):
        for c in range(2):
            Xc = (R_cr[c] @ (R_rw[f] @ (X - C_w[f]).T - C_c[c][:, None])).T
            px, ok = truth[c].raysToPixels(Xc, return_mask=True)
            inside = ok.astype(bool) & (np.linalg.norm(px - np.array(views[c].center), axis=1) < radius - 1)
            inside &= np.linalg.norm(Xc, axis=1) > 0.3
            noisy = px + rng.normal(0, sigma, px.shape)
            seen[c, f] = {i: noisy[i] for i in np.flatnonzero(inside)}
    pairs = []

    def add(c1, f1, c2, f2):
        common = sorted(set(seen[c1, f1]) & set(seen[c2, f2]))
        if len(common) >= 20:
            pairs.append((c1, f1, c2, f2, np.array([seen[c1, f1][i] for i in common]),
                          np.array([seen[c2, f2][i] for i in common])))

    for f in range(frames):
        for c in range(2):
            if f + 1 < frames:
                add(c, f, c, f + 1)
        add(0, f, 1, f)
    return views, truth, R_cr, C_c, pairs


@pytest.fixture(scope="module")
def rig():
    return dual_rig()


def test_calibrate_rig_dual(rig, tmp_path):
    views, truth, R_cr, C_c, pairs = rig
    r = cvomni.calibrateRig(views, pairs, names=["front", "back"], baseline=0.03, lensModels=["division", "kb"])
    assert [c.name for c in r.cameras] == ["front", "back"]
    assert r.cameras[1].camera.model == "kb"
    for c in range(2):
        assert r.cameras[c].extrinsicKnown
        assert cvomni.maxRayAngleBetween(truth[c], r.cameras[c].camera) < 0.2
    assert angle_deg(r.cameras[1].R_cr @ R_cr[1].T) < 0.1
    centre = -r.cameras[1].R_cr.T @ r.cameras[1].t_cr
    assert abs(np.linalg.norm(centre) - 0.03) < 1e-9
    assert np.degrees(np.arccos(np.dot(centre, C_c[1]) / 0.03**2)) < 10
    assert len(r.R_rw) == 3 and list(r.framePosed) == [1, 1, 1]
    assert len(r.inliers) == len(pairs) and r.inliers[0].shape == (len(pairs[0][4]),)
    assert 0 < r.finalRms < 1.0
    assert np.isfinite(r.cameras[1].rotationStdDev) and r.cameras[1].rotationStdDev > 0
    # the result as a rig file (writeRig takes the RigCalibration): cvomni's keeps the uncertainties and the fit
    assert [e["maxAngularErrorDeg"] for e in cvomni.writeRig(r, tmp_path / "rig.json", "cvomni")] == [0, 0]
    back = cvomni.readRig(tmp_path / "rig.json")
    assert [c.name for c in back] == ["front", "back"] and back[1].camera.model == "kb"
    assert back[1].camera.params == r.cameras[1].camera.params and np.array_equal(back[1].R_cr, r.cameras[1].R_cr)
    assert back[1].rotationStdDev == r.cameras[1].rotationStdDev and back[1].numInliers == r.cameras[1].numInliers


def test_calibrate_rig_bad_input(rig):
    views, truth, R_cr, C_c, pairs = rig
    with pytest.raises(ValueError, match="has no pair"):
        cvomni.calibrateRig(views + [views[0]], pairs)
    with pytest.raises(TypeError, match=r"pairs\[0\]"):
        cvomni.calibrateRig(views, [42])
    with pytest.raises(ValueError, match="6 entries"):
        cvomni.calibrateRig(views, [pairs[0][:4]])
    bad = dict(camera1=0, frame1=0, camera2=0, frame2=1, points1=pairs[0][4], points2=pairs[0][5],
               imageSize1=(640, 640), imageSize2=(320, 240))
    with pytest.raises(ValueError, match="one size"):
        cvomni.calibrateRig(views, [bad] + list(pairs[1:]))
    with pytest.raises(ValueError, match="baseline"):
        cvomni.calibrateRig(views, pairs, baseline=-1.0)
    with pytest.raises(ValueError, match="names has 1 entries"):
        cvomni.calibrateRig(views, pairs, names=["x"])
    with pytest.raises(ValueError, match="mask"):
        cvomni.calibrateRig(views, pairs, masks=[np.ones((10, 10), np.uint8), None])
