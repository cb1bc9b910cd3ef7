"""cvomni: self-calibration of omnidirectional (fisheye, > 180 degree) cameras from point correspondences.

After Micusik and Pajdla, "Estimation of omnidirectional camera model from epipolar geometry", CVPR 2003.
The lens is the division model theta = a r / (1 + b r^2) (see OmniCamera); findOmniEssential estimates
(a, b) and the essential matrix from two views; recoverOmniPose gives R, t.

Conventions: pixels (u, v) = (column, row) with the origin at the top-left corner of the top-left pixel;
camera frame x right, y down, z along the optical axis; X2 = R X1 + t, E = [t]x R, q' E p = 0.
Arrays in: float32 or float64, shape (N, 2) or (N, 1, 2) as OpenCV users pass them. Arrays out: float64
numpy arrays owning their memory. Bad input raises ValueError or TypeError with a message naming it.

The renderer's Python interface is the submodule cvomni.render (import it explicitly).
"""

from . import _cvomni
from ._cvomni import *  # noqa: F401,F403  (the bound C++ API)

__version__ = "0.1.0"

__all__ = [name for name in dir(_cvomni) if not name.startswith("_")]
