// findOmniEssential: the algorithm of section 4 of Micusik and Pajdla (CVPR 2003). A 9-point RANSAC of the
// one-parameter lens with the field-of-view prior as the pre-test, a 15-point RANSAC of the two-parameter lens on
// its inliers, the re-linearised least-squares estimate from all inliers, and (beyond the paper) the
// Levenberg-Marquardt refinement of (a, b, R, t), also used as the local optimisation of the robust loops.
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/lens.hpp"
#include "division_model.hpp"
#include "epipolar_residual.hpp"
#include "find_omni_essential.hpp"
#include "fov_prior_conflict.hpp"
#include "essential_input.hpp"
#include "lens_solvers.hpp"
#include "linearization.hpp"
#include "noise_scale.hpp"
#include "recover_omni_pose.hpp"
#include "refine.hpp"
#include "refine_in_model.hpp"
#include "robust_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <time.h>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The stage timer of OmniEssentialStats: thread CPU time where there is one (stable on a loaded machine).
inline double cpuMs()
{
#ifdef CLOCK_THREAD_CPUTIME_ID
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
#else
    return 1e3 * static_cast<double>(getTickCount()) / getTickFrequency();
#endif
}
inline double msSince(double t0) { return cpuMs() - t0; }

// Correspondences in the paper's units: x = affine (u' - center) / scale.
struct Correspondences {
    std::vector<Vec2d> x1, x2;
    std::vector<PolarPoint> p1, p2; // the same points with their radii, for the residual
    void add(const Vec2d& a, const Vec2d& b)
    {
        x1.push_back(a);
        x2.push_back(b);
        p1.push_back(polarOf(a[0], a[1]));
        p2.push_back(polarOf(b[0], b[1]));
    }
    double scale = 1000.0; // pixels per model unit
    double R = 0.5;        // view-field radius, model units
    double thetaM = 1.5;   // half view angle, radians
    int size() const { return static_cast<int>(x1.size()); }
};

struct LensEssential {
    double a = 1.0, b = 0.0;
    Matx33d E;
    bool hasPose = false; //!< R, t below are the pose of E (set by the refinement; a minimal solve has none)
    Matx33d R;
    Vec3d t;
};

// The start of a refinement: the model's own pose when it has one, else the pose by cheirality on its inliers.
bool startOf(const Correspondences& c, const LensEssential& m, const std::vector<uchar>& inlier, LensPose& lp,
             int maxPoints);

// The refined lens and pose as a model.
LensEssential modelOf(const LensPose& lp)
{
    LensEssential m;
    m.a = lp.a;
    m.b = lp.b;
    m.E = lp.essential();
    m.hasPose = true;
    m.R = lp.R;
    m.t = lp.t;
    return m;
}

// The field-of-view check of notes.md: an angular score can be won by collapsing the view field.
inline bool withinFov(double a, double b, double R, double thetaM, double tol)
{
    return std::abs(divisionTheta(R, a, b) - thetaM) <= tol * thetaM;
}

bool raysOf(const Correspondences& c, const int* idx, int n, double a, double b, std::vector<Vec3d>& r1,
            std::vector<Vec3d>& r2)
{
    r1.resize(n);
    r2.resize(n);
    return raysOfPairs(c.p1.data(), c.p2.data(), idx, n, a, b, r1.data(), r2.data());
}

// E of (a, b) from the listed correspondences (those the lens maps).
bool essentialOfLens(const Correspondences& c, const std::vector<int>& idx, double a, double b, Matx33d& E)
{
    std::vector<Vec3d> r1, r2;
    r1.reserve(idx.size());
    r2.reserve(idx.size());
    for (int i : idx) {
        double p[3], q[3];
        if (rayOfPoint(c.p1[i], a, b, p) && rayOfPoint(c.p2[i], a, b, q)) {
            r1.emplace_back(p);
            r2.emplace_back(q);
        }
    }
    return essentialFromRays(r1.data(), r2.data(), nullptr, static_cast<int>(r1.size()), E);
}

// The pose of a lens + essential model, by cheirality on its inliers (the start of the refinement); with
// maxPoints > 0 on at most that many of them, evenly spread (the local optimisation refines on 100 anyway).
bool lensPoseOf(const Correspondences& c, const LensEssential& m, const std::vector<uchar>& inlier, LensPose& lp,
                int maxPoints = 0)
{
    std::vector<int> idx;
    for (int i = 0; i < c.size(); ++i)
        if (inlier[i])
            idx.push_back(i);
    keepEvenlySpread(idx, maxPoints);
    std::vector<Vec3d> r1, r2;
    std::vector<uchar> use(idx.size(), 1);
    r1.resize(idx.size());
    r2.resize(idx.size());
    for (size_t k = 0; k < idx.size(); ++k) {
        double p[3], q[3];
        const int i = idx[k];
        if (!rayOfPoint(c.p1[i], m.a, m.b, p) || !rayOfPoint(c.p2[i], m.a, m.b, q)) {
            use[k] = 0;
            continue;
        }
        r1[k] = Vec3d(p);
        r2[k] = Vec3d(q);
    }
    if (idx.size() < 8)
        return false;
    lp.a = m.a;
    lp.b = m.b;
    return poseFromEssential(m.E, r1.data(), r2.data(), static_cast<int>(idx.size()), use.data(), lp.R, lp.t,
                             nullptr) >= 0;
}

bool startOf(const Correspondences& c, const LensEssential& m, const std::vector<uchar>& inlier, LensPose& lp,
             int maxPoints)
{
    if (!m.hasPose)
        return lensPoseOf(c, m, inlier, lp, maxPoints);
    lp.a = m.a;
    lp.b = m.b;
    lp.R = m.R;
    lp.t = m.t;
    return true;
}

// The LO's score and inliers for the robust loop (Estimator::refine): refineLensPose's MSAC score and final set
// are those of the returned model over the estimator's data, with the loop's threshold (lo.threshold), unless it
// kept the old set (fewer than 8 would remain): then the loop scores again.
void giveScore(double s, std::vector<uchar>& in, std::vector<uchar>& inlier, double* score)
{
    if (!score || std::count(in.begin(), in.end(), 1) < 8)
        return;
    *score = s;
    inlier.swap(in);
}

/** The lens + essential estimator of both stages: minimal samples of 9 (one-parameter lens with the
field-of-view prior, linearised at b0) or 15 (two-parameter lens linearised at (a0, b0)); E from the sample's rays;
the pixel epipolar residual; LO by the Levenberg-Marquardt refinement. */
class LensEssentialEstimator {
public:
    using Model = LensEssential;

    LensEssentialEstimator(const Correspondences& c, int sampleSize, double a0, double b0, double fovTolerance,
                           const RefineSettings* lo)
        : c_(c), m_(sampleSize), a0_(a0), b0_(b0), fovTol_(fovTolerance), lo_(lo), invScale_(1.0 / c.scale)
    {
    }

    int numData() const { return c_.size(); }
    int sampleSize() const { return m_; }

    int generate(const int* sample, std::vector<Model>& models)
    {
        cands_.clear();
        fs_.clear();
        // E of a 9-point candidate for the pre-test: the QEP's null vector is F on the linearised rays, projected
        // to the essential manifold (no rays of the sample, no 8-point solve). The few candidates that pass get the
        // exact E from the sample's rays under the candidate lens in polish(): F is only as good as the
        // linearisation, and scoring with it made stage 1 worse. For 15 points h1..h9 of the two-parameter QEP
        // are too poor even for the pre-test (about 30 times more samples were drawn with them).
        std::copy(sample, sample + m_, sample_);
        if (m_ == 9) {
            if (linearized(sample))
                solveLensOneParameter(lin1_.data(), lin2_.data(), sample, 9, c_.R, c_.thetaM, cands_, &fs_);
            else // a point without a ray at b0 (no candidates) or not finite (the solver throws)
                solveLensOneParameter(c_.x1.data(), c_.x2.data(), sample, 9, c_.R, c_.thetaM, b0_, cands_, &fs_);
        } else
            solveLensTwoParameter(c_.x1.data(), c_.x2.data(), sample, 15, c_.R, a0_, b0_, cands_);
        int added = 0;
        for (size_t j = 0; j < cands_.size(); ++j) {
            const LensCandidate& l = cands_[j];
            if (!validLens(l.a, l.b, c_.R) || !withinFov(l.a, l.b, c_.R, c_.thetaM, fovTol_))
                continue;
            Model model;
            model.a = l.a;
            model.b = l.b;
            if (m_ == 9 ? !essentialFromFundamental(fs_[j], model.E)
                        : !(raysOf(c_, sample, m_, l.a, l.b, r1_, r2_) &&
                            essentialFromRays(r1_.data(), r2_.data(), nullptr, m_, model.E)))
                continue;
            models.push_back(model);
            ++added;
        }
        return added;
    }

    double residual2(const Model& m, int i) const
    {
        return pairResidual2(c_.p1[i], c_.p2[i], m.a, m.b, m.E.val, invScale_);
    }

    //! residual2 of the points begin..end-1 into out[0..], the same values (pairResiduals2)
    void residuals2(const Model& m, int begin, int end, double* out) const
    {
        pairResiduals2(&c_.p1[begin], &c_.p2[begin], end - begin, m.a, m.b, m.E.val, invScale_, out);
    }

    //! residual2 of the points idx[0..n-1] into out[0..], the same values (pairResiduals2At)
    void residuals2At(const Model& m, const int* idx, int n, double* out) const
    {
        pairResiduals2At(c_.p1.data(), c_.p2.data(), idx, n, m.a, m.b, m.E.val, invScale_, out);
    }

    bool polish(Model& m)
    {
        if (m_ != 9)
            return true; // generate gave the exact E already
        return raysOf(c_, sample_, m_, m.a, m.b, r1_, r2_) &&
               essentialFromRays(r1_.data(), r2_.data(), nullptr, m_, m.E);
    }

    bool refine(Model& m, std::vector<uchar>& inlier, double* score)
    {
        if (!lo_)
            return false;
        LensPose lp;
        if (!startOf(c_, m, inlier, lp, 2 * lo_->maxPoints))
            return false;
        std::vector<uchar> in = inlier;
        const double s = refineLensPose(c_.p1.data(), c_.p2.data(), c_.size(), lp, in, *lo_);
        if (!validLens(lp.a, lp.b, c_.R) || !withinFov(lp.a, lp.b, c_.R, c_.thetaM, fovTol_))
            return false;
        m = modelOf(lp);
        giveScore(s, in, inlier, score);
        return true;
    }

private:
    // The 9-point rays of the sample's correspondences linearised at b0, each computed on its first draw (they
    // depend on the point alone); false when one of them has none.
    bool linearized(const int* sample)
    {
        if (linState_.empty()) {
            linState_.assign(c_.size(), 0);
            lin1_.resize(c_.size());
            lin2_.resize(c_.size());
        }
        bool ok = true;
        for (int k = 0; k < m_; ++k) {
            const int i = sample[k];
            if (linState_[i] == 0)
                linState_[i] = linearizeOneParameter(c_.x1[i], c_.R, c_.thetaM, b0_, lin1_[i]) &&
                                       linearizeOneParameter(c_.x2[i], c_.R, c_.thetaM, b0_, lin2_[i])
                                   ? 1
                                   : 2;
            ok = ok && linState_[i] == 1;
        }
        return ok;
    }

    const Correspondences& c_;
    int m_;
    double a0_, b0_, fovTol_;
    const RefineSettings* lo_;
    double invScale_;
    std::vector<LinearizedRay> lin1_, lin2_;
    std::vector<uchar> linState_; //!< per point: 0 not linearised yet, 1 linearised, 2 no ray at b0
    std::vector<LensCandidate> cands_;
    std::vector<Matx33d> fs_;
    std::vector<Vec3d> r1_, r2_;
    int sample_[15] = {};
};

/** The known-lens (oracle) estimator: 8-point samples on the true rays. */
class KnownLensEstimator {
public:
    struct Model {
        Matx33d E;
    };

    KnownLensEstimator(const Correspondences& c, double a, double b, const RefineSettings* lo)
        : c_(c), a_(a), b_(b), lo_(lo)
    {
        const int n = c.size();
        r1_.resize(n);
        r2_.resize(n);
        d1_.resize(n);
        d2_.resize(n);
        ok_.resize(n);
        const double invScale = 1.0 / c.scale;
        for (int i = 0; i < n; ++i) {
            ok_[i] = rayWithDerivative(c.p1[i], a, b, invScale, d1_[i]) &&
                     rayWithDerivative(c.p2[i], a, b, invScale, d2_[i]);
            if (ok_[i]) {
                r1_[i] = Vec3d(d1_[i].ray);
                r2_[i] = Vec3d(d2_[i].ray);
            }
        }
    }

    int numData() const { return c_.size(); }
    int sampleSize() const { return 8; }
    bool polish(Model&) { return true; }

    int generate(const int* sample, std::vector<Model>& models)
    {
        for (int k = 0; k < 8; ++k)
            if (!ok_[sample[k]])
                return 0;
        Model m;
        if (!essentialFromRays(r1_.data(), r2_.data(), sample, 8, m.E))
            return 0;
        models.push_back(m);
        return 1;
    }

    double residual2(const Model& m, int i) const
    {
        if (!ok_[i])
            return kInf;
        const double r = epipolarPixelResidual(d1_[i], d2_[i], m.E.val);
        return r * r;
    }

    /** The 8-point algorithm on every correspondence the lens maps (least squares, no sampling). */
    bool fitAll(Model& m) const
    {
        std::vector<int> idx;
        for (int i = 0; i < numData(); ++i)
            if (ok_[i])
                idx.push_back(i);
        return idx.size() >= 8 && essentialFromRays(r1_.data(), r2_.data(), idx.data(), static_cast<int>(idx.size()), m.E);
    }

    bool refine(Model& m, std::vector<uchar>& inlier, double* score)
    {
        if (!lo_)
            return false;
        LensEssential le;
        le.a = a_;
        le.b = b_;
        le.E = m.E;
        LensPose lp;
        if (!lensPoseOf(c_, le, inlier, lp))
            return false;
        std::vector<uchar> in = inlier;
        const double s = refineLensPose(c_.p1.data(), c_.p2.data(), c_.size(), lp, in, *lo_);
        m.E = lp.essential();
        giveScore(s, in, inlier, score);
        return true;
    }

private:
    const Correspondences& c_;
    double a_, b_;
    const RefineSettings* lo_;
    std::vector<Vec3d> r1_, r2_;
    std::vector<RayDerivative> d1_, d2_;
    std::vector<uchar> ok_;
};

Correspondences toModelUnits(const Mat& p1, const Mat& p2, const OmniCamera& cam)
{
    Correspondences c;
    c.scale = cam.scale;
    c.R = cam.radius / cam.scale;
    c.thetaM = 0.5 * cam.fov * CV_PI / 180.0;
    const int n = p1.rows;
    c.x1.reserve(n);
    c.x2.reserve(n);
    c.p1.reserve(n);
    c.p2.reserve(n);
    for (int i = 0; i < n; ++i)
        c.add(modelPointOf(cam, p1.at<double>(i, 0), p1.at<double>(i, 1)),
              modelPointOf(cam, p2.at<double>(i, 0), p2.at<double>(i, 1)));
    return c;
}


// m: the flags in the canonical order (empty: all 0); canon[k] is the caller's index of the k-th.
void writeMask(OutputArray mask, const std::vector<uchar>& m, const std::vector<int>& canon)
{
    if (!mask.needed())
        return;
    const int n = static_cast<int>(canon.size());
    mask.create(n, 1, CV_8U);
    Mat M = mask.getMat();
    for (int k = 0; k < n; ++k)
        M.at<uchar>(canon[k]) = m.empty() ? 0 : m[k];
}

/** The canonical order of the correspondences: by match score (best first) when there are scores, then
lexicographically by (x1, y1, x2, y2), then by index (only identical correspondences tie, and they are the same
data). The estimate is computed on the points in this order, so it does not depend on the order they are given
in (the samplers draw indices): a permutation gives the same bits and the permuted mask. */
std::vector<int> canonicalOrder(const Mat& p1, const Mat& p2, const std::vector<double>& scores)
{
    const int n = p1.rows;
    // The keys in one array (n x 5: -score, x1, y1, x2, y2), compared in turn, then the index.
    std::vector<double> keys(static_cast<size_t>(n) * 5);
    for (int i = 0; i < n; ++i) {
        const double* a = p1.ptr<double>(i);
        const double* b = p2.ptr<double>(i);
        double* k = &keys[static_cast<size_t>(i) * 5];
        k[0] = scores.empty() ? 0.0 : -scores[i];
        k[1] = a[0], k[2] = a[1], k[3] = b[0], k[4] = b[1];
    }
    // Sorted by the first key that varies (the score, else x1) beside the index, the others consulted on a tie only:
    // the comparisons read contiguous pairs (with indirect comparisons of all five keys the sort and its keys took
    // 3.0 % of findOmniEssential's cycles under perf, 2.3 % so).
    const int first = scores.empty() ? 1 : 0;
    struct Ranked {
        double key;
        int index;
    };
    std::vector<Ranked> ranked(n);
    for (int i = 0; i < n; ++i)
        ranked[i] = Ranked{keys[static_cast<size_t>(i) * 5 + first], i};
    std::sort(ranked.begin(), ranked.end(), [&](const Ranked& x, const Ranked& y) {
        if (x.key != y.key)
            return x.key < y.key;
        const double* a = &keys[static_cast<size_t>(x.index) * 5];
        const double* b = &keys[static_cast<size_t>(y.index) * 5];
        for (int c = 0; c < 5; ++c)
            if (a[c] != b[c])
                return a[c] < b[c];
        return x.index < y.index;
    });
    std::vector<int> canon(n);
    for (int k = 0; k < n; ++k)
        canon[k] = ranked[k].index;
    return canon;
}

Mat rowsInOrder(const Mat& p, const std::vector<int>& canon)
{
    Mat q(p.rows, p.cols, p.type());
    const size_t rowBytes = p.cols * p.elemSize();
    for (int k = 0; k < p.rows; ++k)
        std::memcpy(q.ptr(k), p.ptr(canon[k]), rowBytes);
    return q;
}

// The score both stages are compared with: MSAC (sum of truncated squared residuals) or the LMEDS median;
// inl non-null: also the inlier flags (residual^2 < t2), in the same pass.
double scoreAll(const Correspondences& c, const LensEssential& m, bool lmeds, double t2, std::vector<double>& buf,
                std::vector<uchar>* inl = nullptr)
{
    const int n = c.size();
    buf.resize(n);
    if (inl)
        inl->resize(n);
    const double invScale = 1.0 / c.scale;
    double s = 0;
    pairResiduals2(c.p1.data(), c.p2.data(), n, m.a, m.b, m.E.val, invScale, buf.data());
    for (int i = 0; i < n; ++i) {
        s += std::min(buf[i], t2);
        if (inl)
            (*inl)[i] = buf[i] < t2 ? 1 : 0;
    }
    if (!lmeds)
        return s;
    std::nth_element(buf.begin(), buf.begin() + n / 2, buf.end());
    return buf[n / 2];
}

// The pixel residuals (not squared) of model over all points: what the noise scale is estimated from.
std::vector<double> pixelResiduals(const Correspondences& c, const LensEssential& m)
{
    std::vector<double> r(c.size());
    pairResiduals2(c.p1.data(), c.p2.data(), c.size(), m.a, m.b, m.E.val, 1.0 / c.scale, r.data());
    for (double& x : r)
        x = std::sqrt(x);
    return r;
}

/** The re-linearised least-squares estimate (eq. 8 with the paper's inverted form over n > 15 points): expand at
the current lens, solve, keep the candidate with the best score, until the score stops improving. */
bool leastSquaresLens(const Correspondences& c, const std::vector<int>& idx, LensEssential& model, int rounds,
                      double fovTol, bool lmeds, double t2, bool haveModel, double modelScore = kInf)
{
    if (idx.size() < 15)
        return false;
    std::vector<double> buf;
    // modelScore: the model's score when the caller has it (finite), else it is computed here.
    double best = !haveModel ? kInf : std::isfinite(modelScore) ? modelScore : scoreAll(c, model, lmeds, t2, buf);
    bool improved = false;
    std::vector<LensCandidate> cands;
    for (int round = 0; round < std::max(rounds, 1); ++round) {
        cands.clear();
        solveLensTwoParameter(c.x1.data(), c.x2.data(), idx.data(), static_cast<int>(idx.size()), c.R, model.a,
                              model.b, cands);
        LensEssential roundBest;
        double roundScore = kInf;
        for (const LensCandidate& l : cands) {
            if (!validLens(l.a, l.b, c.R) || !withinFov(l.a, l.b, c.R, c.thetaM, fovTol))
                continue;
            LensEssential m;
            m.a = l.a;
            m.b = l.b;
            if (!essentialOfLens(c, idx, l.a, l.b, m.E))
                continue;
            const double s = scoreAll(c, m, lmeds, t2, buf);
            if (s < roundScore) {
                roundScore = s;
                roundBest = m;
            }
        }
        if (!(roundScore < best))
            break;
        const double da = std::abs(roundBest.a - model.a), db = std::abs(roundBest.b - model.b);
        model = roundBest;
        best = roundScore;
        improved = true;
        if (da < 1e-12 * model.a && db * c.R * c.R < 1e-12)
            break;
    }
    return improved;
}

// RefineOptions::lensModel: "division", "auto" or a model of lensModelNames() beside the paper's, refined from the
// division estimate (refine on, a soft prior or none).
void checkLensModel(const OmniEssentialParams& params)
{
    const std::string& m = params.lensModel;
    if (m == "division")
        return;
    const std::vector<std::string> names = lensModelNames();
    if (m == "equidistant" || (m != "auto" && std::find(names.begin(), names.end(), m) == names.end()))
        CV_Error(Error::StsBadArg, format("params.lensModel must be \"division\", \"auto\" or one of kb, ds, eucm, mei, "
                                          "ocam, radial_poly (got \"%s\")", m.c_str()));
    if (!params.refine)
        CV_Error(Error::StsBadArg, format("params.lensModel \"%s\" is refined from the division estimate: it needs "
                                          "params.refine = true", m.c_str()));
    if (params.fovPriorSigma < 0)
        CV_Error(Error::StsBadArg,
                 format("params.lensModel \"%s\" takes a soft view-angle prior (params.fovPriorSigma > 0) or none; an "
                        "exact view angle (fovPriorSigma < 0) is the division lens's one-parameter model", m.c_str()));
}

void checkArguments(int method, double prob, double threshold, int maxIters, const OmniEssentialParams& params)
{
    // The robust loop's arguments, checked as the RobustOptions they are.
    RobustOptions robust;
    robust.method = static_cast<OmniEstimationMethod>(method);
    robust.confidence = prob;
    robust.threshold = threshold;
    robust.maxIterations = maxIters;
    robust.validate();
    if (params.relinearizeIters < 0)
        CV_Error(Error::StsOutOfRange,
                 format("params.relinearizeIters must be >= 0 (got %d)", params.relinearizeIters));
    if (!std::isfinite(params.fovPriorSigma))
        CV_Error(Error::StsOutOfRange,
                 format("params.fovPriorSigma must be finite, in degrees (0: no prior, > 0: the standard deviation of "
                        "camera0.fov, < 0: camera0.fov is exact) (got %g)",
                        params.fovPriorSigma));
    // Below a micro-degree the prior's weight (1 / sigma^2 against squared pixels) leaves the range of doubles; such a
    // prior is the exact one.
    if (params.fovPriorSigma > 0 && params.fovPriorSigma < 1e-6)
        CV_Error(Error::StsOutOfRange,
                 format("params.fovPriorSigma = %g degrees is too small to weigh against the residuals (>= 1e-6); "
                        "a negative value makes camera0.fov exact",
                        params.fovPriorSigma));
    if (!(params.fovPriorCheck >= 0 && std::isfinite(params.fovPriorCheck)))
        CV_Error(Error::StsOutOfRange,
                 format("params.fovPriorCheck must be >= 0 and finite, in standard deviations (0: the prior is never "
                        "tested) (got %g)",
                        params.fovPriorCheck));
    if (!(params.fovTolerance > 0 && std::isfinite(params.fovTolerance)))
        CV_Error(Error::StsOutOfRange,
                 format("params.fovTolerance must be positive and finite (got %g)", params.fovTolerance));
    checkLensModel(params);
}

// The prior camera0 with a, b ignored: centre, radius, fov, scale and affine must be valid.
OmniCamera checkedPrior(const OmniCamera& camera0)
{
    OmniCamera prior = camera0;
    prior.a = camera0.scale / camera0.radius; // theta(R) = 1 rad: validate() then checks the view field alone
    prior.b = 0.0;
    prior.validate();
    prior.a = lens::DivisionLens::aOfViewAngle(0.0, camera0.radius / camera0.scale, 0.5 * camera0.fov * CV_PI / 180.0);
    prior.validate();
    return prior;
}

// The test of the field-of-view prior against the correspondences (OmniEssentialParams::fovPriorCheck), from the
// prior's result lp (its final set inl). The final refinement without the prior, from lp, gives the data's own
// estimate; the two are then compared on the points that both keep, S: each refit there (one Levenberg-Marquardt
// fit, with and without the prior), and the conflict follows from the two costs on S (fov_prior_conflict.hpp: sums
// of squared residuals over the same points, in units of the noise that S shows). Not the MSAC scores over all
// points: a point that one lens takes in and the other leaves out moves those by up to a threshold^2, several times
// the noise's variance (bench_two_view_seeds --trials 40 --offsets 2 --outliers 0.3 --fov-sigma 1 --fov-check 3,
// 720 pairs, the right prior: mean ray-angle error 0.348 deg here, 0.368 with the MSAC scores, 0.327 untested;
// 10 degrees off: 0.993 and 1.028 against 3.375). When the conflict exceeds the check, the specification is wrong by
// more than the prior and the data allow together: the data's own estimate replaces model and inl.
void testFovPrior(const Correspondences& c, const OmniEssentialParams& params, const RefineSettings& withPrior,
                  const LensPose& lp, LensEssential& model, std::vector<uchar>& inl, OmniEssentialStats& stats)
{
    const int n = c.size();
    RefineSettings ro = withPrior;
    ro.fovPriorSigma = 0;
    LensPose free = lp;
    std::vector<uchar> inFree = inl;
    const double sFree = refineLensPose(c.p1.data(), c.p2.data(), n, free, inFree, ro);
    if (!(validLens(free.a, free.b, c.R) && withinFov(free.a, free.b, c.R, c.thetaM, params.fovTolerance)))
        return;
    std::vector<uchar> both(n);
    int count = 0;
    for (int i = 0; i < n; ++i) {
        both[i] = inl[i] && inFree[i] ? 1 : 0;
        count += both[i];
    }
    if (count < 16)
        return;
    // One fit of each on S (maxRounds 1, no leave-one-out: the Levenberg-Marquardt fit on the set given), and each
    // one's sum of squared residuals there.
    auto fitOnBoth = [&](LensPose m, const RefineSettings& base, double& cost) {
        RefineSettings once = base;
        once.maxRounds = 1;
        once.leaveOneOut = false;
        std::vector<uchar> sel = both;
        refineLensPose(c.p1.data(), c.p2.data(), n, m, sel, once);
        std::vector<double> r2(n);
        lensPoseResiduals2(c.p1.data(), c.p2.data(), n, m.a, m.b, m.essential(), c.scale, r2.data());
        cost = 0;
        for (int i = 0; i < n; ++i)
            if (both[i])
                cost += r2[i];
        return m;
    };
    double dPrior, dFree;
    const LensPose onPrior = fitOnBoth(lp, withPrior, dPrior);
    const LensPose onFree = fitOnBoth(free, ro, dFree);
    if (!std::isfinite(dPrior) || !std::isfinite(dFree))
        return;
    const double degrees = 360.0 / CV_PI;
    const double delta = degrees * (divisionTheta(c.R, onFree.a, onFree.b) - c.thetaM);
    stats.fovPriorConflict = fovPriorConflict(dPrior + fovPriorCost(onPrior.a, onPrior.b, withPrior) - dFree, delta,
                                              params.fovPriorSigma, dFree / (count - 7));
    if (stats.fovPriorConflict > params.fovPriorCheck) {
        model = modelOf(free);
        inl.swap(inFree);
        stats.scoreAfterRefine = sFree;
        stats.fovPriorDropped = true;
    }
}

// The state that the stages of findOmniEssential share: the correspondences, the threshold (with THRESHOLD_AUTO it
// follows the noise scale of the models' residuals), the local optimisation's options, and the current model with
// its inliers and its score.
struct EssentialSearch {
    EssentialSearch(const Correspondences& c_, const OmniEssentialParams& params_) : c(c_), params(params_) {}

    const Correspondences& c;
    const OmniEssentialParams& params;
    bool autoThreshold = false;
    bool lmeds = false;
    bool useLo = false; // local optimisation in the robust loops
    double threshold = 0;
    double t2 = 0;
    RefineSettings lo; // the local optimisation's options, at the current threshold
    std::vector<double> buf;
    LensEssential model;
    bool have = false;
    double scoreKnown = kInf; // MSAC score (t2) of model over all points with inl its inliers, when known
    std::vector<uchar> inl;
    OmniEssentialStats stats;

    // The threshold thr from now on: t2 and the local optimisation's threshold follow it.
    void setThreshold(double thr)
    {
        threshold = thr;
        t2 = thr * thr;
        lo.threshold = thr;
    }

    // The threshold from the residuals of the model (auto only): inl becomes the model's inliers, scoreKnown its
    // MSAC score at the new threshold.
    void adaptThreshold()
    {
        if (!autoThreshold)
            return;
        double thr;
        const double s = estimateNoiseScale(pixelResiduals(c, model), std::sqrt(t2), 0, thr);
        if (!(s > 0))
            return; // too few residuals below the cut: keep the threshold
        setThreshold(thr);
        scoreKnown = scoreAll(c, model, false, t2, buf, &inl);
    }
};

// PROSAC's order when there are match scores (one finite score per correspondence), else none: the canonical order
// is by score already.
std::vector<int> prosacOrder(const OmniEssentialParams& params, int n)
{
    std::vector<int> order;
    if (params.matchScores.empty())
        return order;
    if (static_cast<int>(params.matchScores.size()) != n)
        CV_Error(Error::StsUnmatchedSizes,
                 format("params.matchScores must have one score per correspondence (got %d for %d points)",
                        static_cast<int>(params.matchScores.size()), n));
    for (double s : params.matchScores)
        if (!std::isfinite(s))
            CV_Error(Error::StsBadArg, "params.matchScores contains NaN or infinite values");
    order.resize(n);
    std::iota(order.begin(), order.end(), 0);
    return order;
}

// The local optimisation of the robust loops: a short Levenberg-Marquardt fit on at most 100 of the inliers.
RefineSettings localOptimizationOptions(const Correspondences& c, double threshold)
{
    RefineSettings lo;
    lo.scale = c.scale;
    lo.threshold = threshold;
    lo.viewRadius = c.R;
    lo.maxIters = 5;
    lo.maxRounds = 1;
    lo.maxPoints = 100;
    return lo;
}

// OMNI_LEAST_SQUARES: the re-linearised least-squares QEP on all points, without sampling. False when it finds no
// model.
bool leastSquaresOnAll(EssentialSearch& s)
{
    const int n = s.c.size();
    std::vector<int> all(n);
    std::iota(all.begin(), all.end(), 0);
    s.have = leastSquaresLens(s.c, all, s.model, std::max(s.params.relinearizeIters, 1), s.params.fovTolerance, false,
                              s.t2, false);
    s.stats.leastSquaresAccepted = s.have;
    if (s.have)
        s.adaptThreshold();
    return s.have;
}

// Stage 1, the 9-point pre-test: the one-parameter lens with the field-of-view prior, from the prior's a. Without
// LMEDS the second stage then searches among its inliers at the data's threshold (ro.threshold follows it). False
// when the pre-test finds no model.
bool pretest9(EssentialSearch& s, LoopSettings& ro, double a0)
{
    const double t9 = cpuMs();
    LensEssentialEstimator est(s.c, 9, a0, 0.0, s.params.fovTolerance, s.useLo ? &s.lo : nullptr);
    s.have = robustEstimate(est, ro, s.model, s.inl, &s.stats.stage9);
    s.stats.ms9 = msSince(t9);
    if (!s.lmeds) // the loop's score is the MSAC score over all points, its mask the inliers
        s.scoreKnown = s.stats.stage9.score;
    if (!s.have)
        return false;
    if (!s.lmeds) {
        s.adaptThreshold();
        ro.threshold = s.threshold;
    }
    return true;
}

// The correspondences sub of c as the data of stage 2, and order (PROSAC's, over c) as an order over them (order2).
Correspondences stage15Data(const Correspondences& c, const std::vector<int>& sub, const std::vector<int>& order,
                            std::vector<int>& order2)
{
    Correspondences c2;
    c2.scale = c.scale;
    c2.R = c.R;
    c2.thetaM = c.thetaM;
    std::vector<int> pos(c.size(), -1);
    for (size_t k = 0; k < sub.size(); ++k) {
        c2.add(c.x1[sub[k]], c.x2[sub[k]]);
        pos[sub[k]] = static_cast<int>(k);
    }
    order2.clear();
    for (int i : order)
        if (pos[i] >= 0)
            order2.push_back(pos[i]);
    return c2;
}

// Stage 2, the 15-point stage: the two-parameter lens on the stage-1 inliers (all points without the pre-test),
// linearised at the stage-1 lens. Its model replaces the pre-test's when it scores better over all points.
void stage15(EssentialSearch& s, const LoopSettings& ro, const std::vector<int>& order)
{
    const Correspondences& c = s.c;
    const int n = c.size();
    const double t15 = cpuMs();
    std::vector<int> sub;
    for (int i = 0; i < n; ++i)
        if (!s.have || s.inl[i])
            sub.push_back(i);
    if (sub.size() >= 15) {
        std::vector<int> order2;
        const Correspondences c2 = stage15Data(c, sub, order, order2);
        LoopSettings ro2 = ro;
        ro2.seed = s.params.seed + 1;
        // Local optimisation in stage 2 too: the data are nearly all inliers, but a noisy 15-point model finds only
        // part of them, and the adaptive count then wants many samples; the first LO raises the best inlier ratio
        // to the true one and the loop stops early (docs/benchmarks.md, "Choices in the code").
        const bool lo2 = s.useLo;
        ro2.localOptimization = lo2;
        ro2.order = order2.empty() ? nullptr : order2.data();
        LensEssentialEstimator est(c2, 15, s.model.a, s.model.b, s.params.fovTolerance, lo2 ? &s.lo : nullptr);
        LensEssential m2;
        std::vector<uchar> inl2;
        if (robustEstimate(est, ro2, m2, inl2, &s.stats.stage15)) {
            std::vector<uchar> inlAll;
            const double s2 = scoreAll(c, m2, s.lmeds, s.t2, s.buf, s.lmeds ? nullptr : &inlAll);
            if (!s.have ||
                s2 < (std::isfinite(s.scoreKnown) ? s.scoreKnown : scoreAll(c, s.model, s.lmeds, s.t2, s.buf))) {
                s.model = m2;
                s.have = true;
                s.scoreKnown = s.lmeds ? kInf : s2;
                s.inl.swap(inlAll);
            }
        }
    }
    s.stats.ms15 = msSince(t15);
}

// LMEDS has no threshold: 2.5 robust standard deviations of the residual, as OpenCV.
void lmedsThreshold(EssentialSearch& s)
{
    const int n = s.c.size();
    const double med = scoreAll(s.c, s.model, true, s.t2, s.buf);
    const double sigma = 2.5 * 1.4826 * (1 + 5.0 / std::max(n - 15, 1)) * std::sqrt(med);
    s.t2 = std::max(sigma * sigma, 1e-300);
    s.lo.threshold = std::sqrt(s.t2);
    s.threshold = s.lo.threshold;
}

// The estimate from all inliers: the re-linearised least-squares QEP (kept when it scores better); with run false
// only the model's score is made known.
void leastSquaresOnInliers(EssentialSearch& s, bool run)
{
    const Correspondences& c = s.c;
    const int n = c.size();
    const double tls = cpuMs();
    const double score0 = std::isfinite(s.scoreKnown) ? s.scoreKnown : scoreAll(c, s.model, false, s.t2, s.buf, &s.inl);
    std::vector<int> idx;
    for (int i = 0; i < n; ++i)
        if (s.inl[i])
            idx.push_back(i);
    s.stats.leastSquaresAccepted = run && leastSquaresLens(c, idx, s.model, s.params.relinearizeIters,
                                                           s.params.fovTolerance, false, s.t2, true, score0);
    s.scoreKnown = s.stats.leastSquaresAccepted ? kInf : score0; // else model and inl are unchanged
    s.stats.msLeastSquares = msSince(tls);
}

// The robust stages of section 4: the 9-point pre-test (with params.pretest9), the 15-point stage (with 15 points
// or more), the LMEDS threshold, and the least-squares estimate from all inliers. False when no model was found.
bool robustStages(EssentialSearch& s, OmniEstimationMethod method, double prob, int maxIters,
                  const std::vector<int>& order, double a0)
{
    const OmniEssentialParams& params = s.params;
    LoopSettings ro;
    ro.method = method;
    ro.prob = prob;
    ro.threshold = s.threshold;
    ro.maxIters = maxIters;
    ro.seed = params.seed;
    ro.localOptimization = s.useLo;
    ro.order = order.empty() ? nullptr : order.data();
    if (params.pretest9 && !pretest9(s, ro, a0))
        return false;
    // With local optimisation the pre-test's models are already two-parameter estimates: its LO fits (a, b, R, t)
    // by Levenberg-Marquardt on the inliers, and the final refinement follows. The 15-point RANSAC still searches
    // the lens from its own samples of the pre-test's inliers, and now and then finds the basin that the pre-test's
    // LO missed (a lens tens of degrees off at the rim that still explains most of the inliers), which lowers the
    // mean error at a small cost in time (docs/benchmarks.md, "Choices in the code"). The least-squares QEP on all
    // inliers then changes nothing; with LO it is skipped (it runs for the paper's estimate, refine = false, and
    // without the pre-test).
    const bool skipLeastSquares = params.pretest9 && s.useLo;
    const bool twoStageable = s.c.size() >= 15;
    if (twoStageable)
        stage15(s, ro, order);
    if (s.have && !s.lmeds && !params.pretest9)
        s.adaptThreshold(); // the first threshold of a single-stage loop
    if (!s.have)
        return false;
    if (s.lmeds)
        lmedsThreshold(s);
    leastSquaresOnInliers(s, twoStageable && !skipLeastSquares);
    return true;
}

// The options of the final refinement at the threshold sqrt(t2).
RefineSettings finalRefineOptions(const Correspondences& c, double t2, const OmniEssentialParams& params)
{
    RefineSettings ro;
    ro.scale = c.scale;
    ro.threshold = std::sqrt(t2);
    ro.viewRadius = c.R;
    ro.maxIters = 30;
    ro.maxRounds = 4;
    ro.leaveOneOut = true;
    // Least squares on the selected set, in effect (Cauchy weight >= 0.99 below the threshold): the set is bounded by
    // the threshold already (and cleaned by the leave-one-out test), so a Cauchy loss at the threshold only
    // down-weights true inliers at 2-3 sigma, and the MSAC score that picks the estimate is itself least squares on
    // the set. With it and leave-one-out passes until none drops a point, on the noise benchmark's data (1 px, 160
    // trials x 9 pairs, seeds 2000000+): 30 % outliers, mean ray-angle error 1.200 -> 1.144 deg (paired difference
    // -0.057 +- 0.019), median 0.699 -> 0.669; 0 % outliers, mean 0.647 -> 0.635 (-0.013 +- 0.007). The gain is in
    // the tail (fewer pairs far off), not typical.
    ro.lossScale = 10.0 * ro.threshold;
    // Cheirality in the selection (cheiralityCut): a wrong match on a wrong lens's epipolar curve lands behind a
    // camera about half the time. On the noise benchmark's data (scripts/bench_two_view_seeds.py --trials 40
    // --offsets 4, 1440 pairs, 1 px): 30 % outliers, median ray-angle error 0.694 -> 0.585 deg (paired mean -0.261
    // +- 0.030), precision 0.9922 -> 0.9968; 15 %, 0.522 -> 0.457 (-0.106 +- 0.017); 0 %, identical.
    ro.cheirality = true;
    // The field-of-view prior, centred on camera0's fov: the refinement minimises its term with the residuals, and
    // the refined model is kept when the sum does not rise (the exact prior has no term: refineLensPose moves the
    // start onto theta(R) = theta_m and keeps it there).
    ro.fovPriorSigma = params.fovPriorSigma;
    ro.thetaM = c.thetaM;
    return ro;
}

// One pass of the final refinement: Levenberg-Marquardt of (a, b, R, t) on the inliers from the current model,
// kept when it is a valid lens within the field of view and its score (with the prior's term) does not rise; then
// the test of the field-of-view prior, when asked for.
void refinementPass(EssentialSearch& s)
{
    const Correspondences& c = s.c;
    const OmniEssentialParams& params = s.params;
    const int n = c.size();
    ++s.stats.refinePasses;
    LensPose lp;
    if (!startOf(c, s.model, s.inl, lp, 0))
        return;
    const RefineSettings ro = finalRefineOptions(c, s.t2, params);
    const double priorBefore = fovPriorCost(lp.a, lp.b, ro);
    std::vector<uchar> inRefined = s.inl;
    // The MSAC score of the refined model and its inliers over all points, unless it kept the old set (fewer than 8
    // would remain): then they are computed again. before: the start's, with the same selection (cheirality
    // included), what the statistics compare.
    double before;
    double score = refineLensPose(c.p1.data(), c.p2.data(), n, lp, inRefined, ro, &before);
    before += priorBefore;
    s.stats.scoreBeforeRefine = s.stats.scoreAfterRefine = before;
    const LensEssential refined = modelOf(lp);
    if (std::count(inRefined.begin(), inRefined.end(), 1) < 8)
        score = scoreAll(c, refined, false, s.t2, s.buf, &inRefined);
    score += fovPriorCost(lp.a, lp.b, ro);
    if (validLens(lp.a, lp.b, c.R) && withinFov(lp.a, lp.b, c.R, c.thetaM, params.fovTolerance) && score <= before) {
        s.model = refined;
        s.stats.refined = true;
        s.stats.scoreAfterRefine = score;
        s.inl.swap(inRefined);
        if (params.fovPriorSigma > 0 && params.fovPriorCheck > 0)
            testFovPrior(c, params, ro, lp, s.model, s.inl, s.stats);
    }
}

// The final refinement and the threshold re-estimation. With THRESHOLD_AUTO the scale is estimated again from the
// refined model's residuals, and the refinement repeated at the new threshold while it moves by more than 5 % (twice
// at most). Also the statistics of the returned model: its noise scale, threshold and scores.
void finalRefinement(EssentialSearch& s)
{
    const Correspondences& c = s.c;
    const OmniEssentialParams& params = s.params;
    s.stats.scoreBeforeRefine =
        std::isfinite(s.scoreKnown) ? s.scoreKnown : scoreAll(c, s.model, false, s.t2, s.buf, &s.inl);
    s.stats.scoreAfterRefine = s.stats.scoreBeforeRefine;
    const double tref = cpuMs();
    // sigmaFinal: the scale of the returned model's residuals, when known.
    const int fitted = params.fovPriorSigma < 0 ? 6 : 7;
    double sigmaFinal = -1;
    for (int pass = 0;; ++pass) {
        if (params.refine)
            refinementPass(s);
        if (s.lmeds || !s.autoThreshold)
            break;
        double thr;
        const double sNew = estimateNoiseScale(pixelResiduals(c, s.model), std::sqrt(s.t2), fitted, thr);
        if (!(sNew > 0))
            break;
        sigmaFinal = sNew;
        const double tNow = std::sqrt(s.t2);
        if (!(std::abs(thr - tNow) > 0.05 * tNow) || pass == 2)
            break;
        sigmaFinal = -1;
        s.setThreshold(thr);
        scoreAll(c, s.model, false, s.t2, s.buf, &s.inl);
        if (!params.refine)
            break;
    }
    if (sigmaFinal < 0) {
        double thr;
        sigmaFinal = estimateNoiseScale(pixelResiduals(c, s.model), s.threshold, fitted, thr);
    }
    s.stats.noiseSigma = sigmaFinal;
    s.stats.threshold = s.threshold;
    s.stats.thresholdEstimated = s.autoThreshold;
    s.stats.msRefine = msSince(tref);
}

// The refinement in params.lensModel from the division estimate (refine_in_model.hpp): camera, E, the selection and
// the statistics become that model's, unless "auto" keeps the division estimate.
void refineInLensModel(EssentialSearch& s, const Mat& p1, const Mat& p2, const OmniCamera& prior, OmniCamera& camera,
                       Matx33d& E)
{
    LensPose lp;
    if (!lensPoseOf(s.c, s.model, s.inl, lp))
        return;
    const double tref = cpuMs();
    // The prior's test is the division refinement's: where it dropped the prior, the model goes without it too.
    RefineOptions opts = s.params;
    if (s.stats.fovPriorDropped)
        opts.fovPriorSigma = 0;
    const TwoViewInModel m = refineTwoViewInModel(p1, p2, camera, lp.R, lp.t, s.threshold, s.autoThreshold,
                                                  s.params.lensModel, prior, opts);
    s.stats.msLensModel = msSince(tref);
    if (m.inliers.empty())
        return; // "auto" kept the division estimate
    camera = m.camera;
    camera.width = prior.width;
    camera.height = prior.height;
    E = Matx33d(0, -m.t[2], m.t[1], m.t[2], 0, -m.t[0], -m.t[1], m.t[0], 0) * m.R;
    s.inl = m.inliers;
    s.stats.threshold = m.threshold;
    s.stats.noiseSigma = m.noiseSigma;
}

} // namespace

Mat findOmniEssentialImpl(InputArray points1, InputArray points2, const OmniCamera& camera0, OmniCamera& camera,
                          OmniEstimationMethod method, double prob, double threshold, int maxIters, OutputArray mask,
                          const OmniEssentialParams& params, OmniEssentialStats* statsOut)
{
    checkArguments(method, prob, threshold, maxIters, params);
    // THRESHOLD_AUTO: the first stage runs at a start threshold, and the threshold follows the noise scale of the
    // models' residuals from then on (noise_scale.hpp).
    const bool autoThreshold = threshold == THRESHOLD_AUTO;
    if (autoThreshold)
        threshold = kNoiseStartThreshold;
    const OmniCamera prior = checkedPrior(camera0);
    Mat p1in, p2in;
    pointPairArguments(points1, points2, p1in, p2in);
    const int n = p1in.rows;
    const int minimal = (method == OMNI_LEAST_SQUARES || !params.pretest9) ? 15 : 9;
    if (n < minimal)
        CV_Error(Error::StsBadArg,
                 format("findOmniEssential needs at least %d correspondences for this method (got %d)%s", minimal, n,
                        minimal == 9 ? "" : "; with RANSAC or LMEDS and pretest9 = true, 9 suffice"));
    const std::vector<int> order = prosacOrder(params, n);
    const std::vector<int> canon = canonicalOrder(p1in, p2in, params.matchScores);
    const Mat p1 = rowsInOrder(p1in, canon), p2 = rowsInOrder(p2in, canon);

    const Correspondences c = toModelUnits(p1, p2, prior);
    EssentialSearch s(c, params);
    s.autoThreshold = autoThreshold;
    s.lmeds = method == OMNI_LMEDS;
    s.useLo = params.refine && params.localOptimization;
    s.threshold = threshold;
    s.t2 = threshold * threshold;
    s.lo = localOptimizationOptions(c, threshold);
    s.model.a = prior.a;
    s.model.b = 0.0;
    camera = camera0;

    const bool found = method == OMNI_LEAST_SQUARES ? leastSquaresOnAll(s)
                                                    : robustStages(s, method, prob, maxIters, order, prior.a);
    if (!found) {
        writeMask(mask, std::vector<uchar>(), canon);
        if (statsOut)
            *statsOut = s.stats;
        return Mat();
    }
    finalRefinement(s);
    camera = cameraWithLens(camera, s.model.a, s.model.b);
    Matx33d E = s.model.E;
    if (params.lensModel != "division")
        refineInLensModel(s, p1, p2, prior, camera, E);
    writeMask(mask, s.inl, canon);
    if (statsOut)
        *statsOut = s.stats;
    return Mat(E).clone();
}

Mat findEssentialKnownLens(InputArray points1, InputArray points2, const OmniCamera& camera, int method,
                           const LoopSettings& options, bool finalRefinement, OutputArray mask, RobustStats* stats)
{
    if (method != OMNI_RANSAC && method != OMNI_LEAST_SQUARES)
        CV_Error(Error::StsBadFlag, format("method must be OMNI_RANSAC (%d) or OMNI_LEAST_SQUARES (%d) (got %d)",
                                           OMNI_RANSAC, OMNI_LEAST_SQUARES, method));
    const double threshold = options.threshold;
    if (!(threshold > 0))
        CV_Error(Error::StsOutOfRange, format("the known-lens estimate needs a positive threshold (got %g)", threshold));
    checkArguments(OMNI_RANSAC, options.prob, threshold, options.maxIters, OmniEssentialParams());
    camera.validate();
    requirePaperLens(camera, "the essential matrix of a known lens");
    Mat p1in, p2in;
    pointPairArguments(points1, points2, p1in, p2in);
    const int n = p1in.rows;
    if (n < 8)
        CV_Error(Error::StsBadArg, format("the essential matrix needs at least 8 correspondences (got %d)", n));
    const std::vector<int> canon = canonicalOrder(p1in, p2in, std::vector<double>());
    const Correspondences c = toModelUnits(rowsInOrder(p1in, canon), rowsInOrder(p2in, canon), camera);
    RefineSettings lo = localOptimizationOptions(c, threshold);
    lo.fixLens = true;
    KnownLensEstimator est(c, camera.a, camera.b, options.localOptimization ? &lo : nullptr);
    LoopSettings ro = options;
    ro.method = OMNI_RANSAC;
    KnownLensEstimator::Model m;
    std::vector<uchar> inl;
    const bool found = method == OMNI_LEAST_SQUARES ? est.fitAll(m) : robustEstimate(est, ro, m, inl, stats);
    if (!found) {
        writeMask(mask, std::vector<uchar>(), canon);
        return Mat();
    }
    if (method == OMNI_LEAST_SQUARES)
        inlierMask(est, m, threshold * threshold, inl);
    LensEssential le;
    le.a = camera.a;
    le.b = camera.b;
    le.E = m.E;
    LensPose lp;
    if (finalRefinement && method == OMNI_RANSAC && lensPoseOf(c, le, inl, lp)) {
        // The pose on all the inliers, selected again (with cheirality) as findOmniEssential's final refinement.
        RefineSettings fin = lo;
        fin.maxIters = 30;
        fin.maxRounds = 4;
        fin.maxPoints = 0;
        fin.lossScale = 10.0 * threshold;
        fin.cheirality = true;
        refineLensPose(c.p1.data(), c.p2.data(), n, lp, inl, fin);
        m.E = lp.essential();
    }
    writeMask(mask, inl, canon);
    return Mat(m.E).clone();
}

} // namespace detail

Mat findOmniEssential(InputArray points1, InputArray points2, const OmniCamera& camera0, OmniCamera& camera,
                      OmniEstimationMethod method, double prob, double threshold, int maxIters, OutputArray mask,
                      const OmniEssentialParams& params)
{
    return detail::findOmniEssentialImpl(points1, points2, camera0, camera, method, prob, threshold, maxIters, mask,
                                         params, nullptr);
}

Mat findOmniEssential(InputArray points1, InputArray points2, const OmniCamera& camera0, OmniCamera& camera,
                      OmniEssentialInfo& info, OmniEstimationMethod method, double prob, double threshold, int maxIters,
                      OutputArray mask, const OmniEssentialParams& params)
{
    detail::OmniEssentialStats stats;
    Mat m;
    const Mat E = detail::findOmniEssentialImpl(points1, points2, camera0, camera, method, prob, threshold, maxIters,
                                                m, params, &stats);
    info = OmniEssentialInfo();
    info.thresholdEstimated = threshold == THRESHOLD_AUTO;
    info.threshold = threshold;
    if (!E.empty()) {
        info.noiseSigma = stats.noiseSigma;
        info.threshold = stats.threshold;
        info.numInliers = countNonZero(m);
    }
    if (mask.needed())
        m.copyTo(mask);
    return E;
}

} // namespace omni
} // namespace cv
