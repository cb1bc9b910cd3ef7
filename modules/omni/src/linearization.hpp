// The linearisation of the omnidirectional ray (Micusik and Pajdla, CVPR 2003, eq. 7), the matrices D1, D2, D3 of
// the quadratic eigenvalue problem (eq. 8) for both lens models, and re-linearisation. The rows are derived again
// below from eq. (7), the paper's table of them being missing from its text. All quantities in the paper's units
// (centred image points divided by the scale).
#ifndef OMNI_SRC_LINEARIZATION_HPP
#define OMNI_SRC_LINEARIZATION_HPP

#include "lens_solvers.hpp"

#include <opencv2/core.hpp>

namespace cv {
namespace omni {
namespace detail {

/** A ray linearised around an expansion point (eq. 7): p(a, b) ~ (u, v, w + a s + b t).
Two-parameter model at (a0, b0), with f(r) = r / tan(theta(r)), theta = a r / (1 + b r^2) (lens::DivisionLens):
  s = f_a = -r^2 / ((1 + b0 r^2) sin^2 g),  t = f_b = -(a0 r^2 / (1 + b0 r^2)) f_a,  g = a0 r / (1 + b0 r^2),
  w = f(a0, b0) - a0 s - b0 t.
One-parameter model (field-of-view prior a = (1 + b R^2) theta_m / R) at b0: s = 0,
  t = df/db = -(r / sin^2 g) dg/db,  dg/db = (theta_m / R) r (R^2 - r^2) / (1 + b0 r^2)^2,  w = f(b0) - b0 t.
At the expansion point the linearised ray is the exact ray (u, v, f). */
struct LinearizedRay {
    double u, v, w, s, t;
};

/** f(r) = r cot(theta(r)) of the two-parameter model, the third coordinate of the ray (u, v, f). Returns false
where the lens has no ray (lens::DivisionLens::inDomain: |b r^2| >= 1, a <= 0 or theta outside [0, pi]) and at
theta = pi (f infinite there). */
bool rayDepth(double r, double a, double b, double& f);

/** Linearisation of the two-parameter model at (a0, b0) of the image point x (model units). Returns false where
the expansion lens has no ray at x (see rayDepth) or the result is not finite. */
bool linearizeTwoParameter(const Vec2d& x, double a0, double b0, LinearizedRay& p);

/** Linearisation of the one-parameter model (a = (1 + b R^2) theta_m / R, R the view-field radius in model units,
theta_m the half view angle in radians) at b0. Returns false as linearizeTwoParameter. */
bool linearizeOneParameter(const Vec2d& x, double R, double thetaM, double b0, LinearizedRay& p);

/** One row of D1, D2, D3 (15 entries each) of the two-parameter QEP (D1 + a D2 + a^2 D3) h = 0 for the pair
p (view 1), q (view 2), q' F p = 0, h = (F11, F12, F13, F21, F22, F23, F31, F32, F33, bF13, bF23, bF31, bF32,
bF33, b^2 F33). With X, Y, W, S, T of q and x, y, w, s, t of p:
  D1 = [Xx, Xy, Xw, Yx, Yy, Yw, Wx, Wy, Ww, Xt, Yt, Tx, Ty, Wt + Tw, Tt]
  D2 = [0, 0, Xs, 0, 0, Ys, Sx, Sy, Sw + Ws, 0, 0, 0, 0, St + Ts, 0]
  D3 = [0, 0, 0, 0, 0, 0, 0, 0, Ss, 0, 0, 0, 0, 0, 0] */
void qepRowTwoParameter(const LinearizedRay& p, const LinearizedRay& q, double d1[15], double d2[15],
                        double d3[15]);

/** One row of the one-parameter QEP (D1 + b D2 + b^2 D3) f = 0 in f = (F11, ..., F33):
  D1 = [Xx, Xy, Xw, Yx, Yy, Yw, Wx, Wy, Ww], D2 = [0, 0, Xt, 0, 0, Yt, Tx, Ty, Wt + Tw], D3 = [0, ..., 0, Tt]. */
void qepRowOneParameter(const LinearizedRay& p, const LinearizedRay& q, double d1[9], double d2[9], double d3[9]);

/** h of eq. 8 for a fundamental-like matrix F and b. */
Vec<double, 15> qepUnknownsTwoParameter(const Matx33d& F, double b);

/** The n x 15 matrices D1, D2, D3 (CV_64F) of n correspondences (x1[idx[i]], x2[idx[i]]), or of the first n when
idx is null, linearised at (a0, b0). Returns false (matrices undefined) when a point has no ray at the expansion
point. */
bool buildQepTwoParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double a0, double b0, Mat& D1,
                          Mat& D2, Mat& D3);

/** As buildQepTwoParameter for the one-parameter model: n x 9 matrices, expansion at b0. */
bool buildQepOneParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double thetaM,
                          double b0, Mat& D1, Mat& D2, Mat& D3);

/** Re-linearisation of the two-parameter model (notes.md: one linearisation at b0 = 0 is biased). Starting from
lens, repeats: expand at the current (a, b), solve with solveLensTwoParameter (square for n == 15, the
least-squares form for n > 15), and move to the candidate closest to the current lens (largest difference of
theta(r) at r = R/4, R/2, 3R/4, R), until a and b change by less than tol (|da| / a and |db| R^2), or by less than
1e-6 and no less than in the round before (the rounding floor of a nearly double root), or maxRounds.
The nearest candidate is taken, not the best-scoring one: this refines a given estimate and never jumps to another
solution (the robust loop chooses between solutions). n >= 15 correspondences, R > 0 the view-field radius in model
units. On success lens holds the converged (a, b) and the function returns the number of rounds (>= 1); it
returns 0, lens unchanged, when a round has no valid candidate or the iteration does not converge.
Throws cv::Exception on bad arguments. */
int relinearizeLensTwoParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R,
                                LensCandidate& lens, int maxRounds = 20, double tol = 1e-10);

/** As relinearizeLensTwoParameter for the one-parameter model (n >= 9, solveLensOneParameter); lens.a follows
from lens.b and the prior: a = (1 + b R^2) theta_m / R. Only lens.b is read as the starting point. */
int relinearizeLensOneParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double thetaM,
                                LensCandidate& lens, int maxRounds = 20, double tol = 1e-10);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
