// Interface between the QEP lens solvers (Micusik and Pajdla, CVPR 2003, sections 2.2-4) and the robust loop.
// Implemented in linearization.cpp / solver_9pt.cpp / solver_15pt.cpp / ...; used by find_omni_essential.cpp.
#ifndef OMNI_SRC_LENS_SOLVERS_HPP
#define OMNI_SRC_LENS_SOLVERS_HPP

#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** A lens hypothesis (a, b) in the paper's units. */
struct LensCandidate {
    double a;
    double b;
};

/** 9-point solver of the one-parameter model with the field-of-view prior (section 2.1 ad ii):
a = (1 + b R^2) theta_m / R, the QEP (D1 + b D2 + b^2 D3) f = 0 in the 9 entries of F, linearised at b0.
x1, x2: n >= 9 centred, scaled image points (model units) of views 1 and 2 (indices idx[0..n-1] into the
arrays when idx is not null). R: view-field radius in model units; thetaM: half view angle (radians).
Appends every real b whose lens is valid over the view field (|b| R^2 < 1) to out; returns how many.
When fundamentals is not null, it receives one F per appended candidate (the QEP's null vector, q' F p = 0 on the
linearised rays (u, v, f), unit Frobenius norm): the essential matrix of the candidate up to the linearisation. */
int solveLensOneParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double thetaM,
                          double b0, std::vector<LensCandidate>& out, std::vector<Matx33d>* fundamentals = nullptr);

struct LinearizedRay; // linearization.hpp

/** The checks every lens solver (and the re-linearisations) makes of its input first: the point arrays, at least
minimal correspondences, a positive view-field radius R; who names the function in the messages. */
inline void checkSolverInput(const Vec2d* x1, const Vec2d* x2, int n, int minimal, double R, const char* who)
{
    if (!x1 || !x2)
        CV_Error(Error::StsNullPtr, format("%s: the point arrays must not be null", who));
    if (n < minimal)
        CV_Error(Error::StsBadArg, format("%s: needs at least %d correspondences (got %d)", who, minimal, n));
    if (!(std::isfinite(R) && R > 0))
        CV_Error(Error::StsOutOfRange, format("%s: the view-field radius R must be positive (got %g)", who, R));
}

/** solveLensOneParameter on rays linearised already: p1[i], p2[i] are linearizeOneParameter of x1[i], x2[i] at b0
(all valid). The same candidates, bit for bit; the robust loop linearises every point once instead of every sample's
points each time. No argument checks beyond debug assertions. */
int solveLensOneParameter(const LinearizedRay* p1, const LinearizedRay* p2, const int* idx, int n, double R,
                          double thetaM, std::vector<LensCandidate>& out, std::vector<Matx33d>* fundamentals = nullptr);

/** 15-point solver of the two-parameter model (eq. 8): (D1 + a D2 + a^2 D3) h = 0, 15 unknowns, linearised at
(a0, b0); n == 15 solves the square QEP, n > 15 the paper's inverted least-squares form
polyeig(D1'D3, D1'D2, D1'D1). Appends the real candidates with 0 < a < 10 and a valid lens over the view field
(radius R, model units), b chosen from the six products of h; returns how many. fundamentals: as for
solveLensOneParameter, F = (h1 .. h9). */
int solveLensTwoParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double a0,
                          double b0, std::vector<LensCandidate>& out, std::vector<Matx33d>* fundamentals = nullptr);

/** The essential matrix of n >= 8 ray pairs (q' E p = 0): the 8-point algorithm on unit rays, projected to the
essential manifold (two equal singular values, one zero). rays with idx as above. Returns false when degenerate. */
bool essentialFromRays(const Vec3d* rays1, const Vec3d* rays2, const int* idx, int n, Matx33d& E);

/** The nearest essential matrix (singular values (1, 1, 0)) to a rank-2-ish F (Frobenius norm), by the
closed-form 3x3 eigen decomposition of F'F (fast; for the robust loop's pre-test). Returns false when F has
fewer than two non-zero singular values or is not finite. */
bool essentialFromFundamental(const Matx33d& F, Matx33d& E);

/** Oliensis error (eqs. 9-10) of one pair of unit rays. */
double oliensisError(const Vec3d& p, const Vec3d& q, const Matx33d& E);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
