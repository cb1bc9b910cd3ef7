// The initialisation of a rig's calibration (rig_initialisation.hpp).
#include "rig_initialisation.hpp"

#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/motion_selection.hpp"
#include "opencv2/omni/sequence.hpp"

#include "../lens/division.hpp"
#include "../lens_solvers.hpp"
#include "../recover_omni_pose.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>

namespace cv {
namespace omni {
namespace detail {

namespace {

/** The pixel of camera `from` at u in the view field of camera `to`: the same offset from the centre, after affine,
in units of the radius. */
Point2d intoViewField(const Point2d& u, const OmniCamera& from, const OmniCamera& to)
{
    const Vec2d x = from.affine * Vec2d(u.x - from.center.x, u.y - from.center.y) * (to.radius / from.radius);
    const Vec2d y = to.affine.inv() * x;
    return to.center + Point2d(y[0], y[1]);
}

double median(std::vector<double> v)
{
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

/** The rotation nearest M (Frobenius). */
Matx33d nearestRotation(const Matx33d& M)
{
    Matx33d U, Vt;
    Vec3d w;
    SVD::compute(M, w, U, Vt);
    Matx33d R = U * Vt;
    if (determinant(R) < 0) {
        U(0, 2) = -U(0, 2);
        U(1, 2) = -U(1, 2);
        U(2, 2) = -U(2, 2);
        R = U * Vt;
    }
    return R;
}

Matx33d skew(const Vec3d& v) { return Matx33d(0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0); }

/** An edge of a rotation graph: R_b = R R_a for nodes a, b, weight w. */
struct RotationEdge {
    int a, b;
    Matx33d R;
    double w;
};

/** Rotations of the nodes reached from the roots (in order) over the edges: a spanning tree that takes the heaviest
edge first (Prim), then ten rounds of averaging every non-root node over all its edges (the chordal mean). Returns per
node the root of its component (-1: not reached). */
std::vector<int> averageRotations(int n, const std::vector<int>& roots, const std::vector<RotationEdge>& edges,
                                  std::vector<Matx33d>& R)
{
    R.assign(n, Matx33d::eye());
    std::vector<int> root(n, -1);
    for (int r : roots) {
        if (root[r] >= 0)
            continue;
        root[r] = r;
        using Item = std::pair<double, int>; // weight, edge
        std::priority_queue<Item> queue;
        auto push = [&](int node) {
            for (size_t e = 0; e < edges.size(); ++e)
                if ((edges[e].a == node && root[edges[e].b] < 0) || (edges[e].b == node && root[edges[e].a] < 0))
                    queue.push({edges[e].w, static_cast<int>(e)});
        };
        push(r);
        while (!queue.empty()) {
            const RotationEdge& e = edges[queue.top().second];
            queue.pop();
            if (root[e.a] >= 0 && root[e.b] >= 0)
                continue;
            const int next = root[e.a] >= 0 ? e.b : e.a;
            R[next] = next == e.b ? e.R * R[e.a] : e.R.t() * R[e.b];
            root[next] = r;
            push(next);
        }
    }
    for (int round = 0; round < 10; ++round)
        for (int v = 0; v < n; ++v) {
            if (root[v] < 0 || root[v] == v)
                continue;
            Matx33d M = Matx33d::zeros();
            for (const RotationEdge& e : edges) {
                if (e.b == v && root[e.a] >= 0)
                    M += e.w * (e.R * R[e.a]);
                else if (e.a == v && root[e.b] >= 0)
                    M += e.w * (e.R.t() * R[e.b]);
            }
            R[v] = nearestRotation(M);
        }
    return root;
}

} // namespace

OmniCamera lensOfCamera(const OmniCamera& viewField, double alpha, double beta)
{
    const double R = viewField.radius / viewField.scale;
    OmniCamera c = viewField;
    c.model = "division";
    c.params.clear();
    c.a = alpha / R;
    c.b = beta / (R * R);
    c.fov = 2 * lens::DivisionLens::theta(R, c.a, c.b) * 180 / CV_PI;
    return c;
}

OmniCamera oneParameterLens(const OmniCamera& viewField, double beta)
{
    const double R = viewField.radius / viewField.scale, thetaM = 0.5 * viewField.fov * CV_PI / 180;
    return lensOfCamera(viewField, lens::DivisionLens::aOfViewAngle(beta / (R * R), R, thetaM) * R, beta);
}

std::vector<RigPairEstimate> estimateRigPairs(const RigInput& in, const RigCalibrationParams& params)
{
    std::vector<RigPairEstimate> est(in.pairs.size());
    for (size_t k = 0; k < in.pairs.size(); ++k) {
        const RigPair& p = in.pairs[k];
        const Mat& use = in.usable[k];
        if (countNonZero(use) < params.minPairMatches)
            continue;
        const OmniCamera& c1 = in.cameras[p.camera1];
        const OmniCamera& c2 = in.cameras[p.camera2];
        Mat q1, q2;
        std::vector<int> idx;
        for (int n = 0; n < p.points1.rows; ++n) {
            if (!use.at<uchar>(n))
                continue;
            const Point2d u2(p.points2.at<double>(n, 0), p.points2.at<double>(n, 1));
            const Point2d v2 = p.camera1 == p.camera2 ? u2 : intoViewField(u2, c2, c1);
            q1.push_back(Mat(Matx12d(p.points1.at<double>(n, 0), p.points1.at<double>(n, 1))));
            q2.push_back(Mat(Matx12d(v2.x, v2.y)));
            idx.push_back(n);
        }
        OmniCamera prior = OmniCamera::fromViewField(c1.center, c1.radius, c1.fov, c1.scale), lens;
        prior.affine = c1.affine;
        RobustOptions robust = params.robust;
        robust.seed += static_cast<uint64_t>(k);
        OmniEssentialInfo info;
        Mat mask;
        try {
            const Mat E = findOmniEssential(q1, q2, prior, lens, robust, params.essential, mask, &info);
            if (E.empty() || countNonZero(mask) < params.minPairMatches)
                continue;
            RigPairEstimate& e = est[k];
            const double R = c1.radius / c1.scale;
            e.alpha = lens.a * R;
            e.beta = lens.b * R * R;
            e.inliers = Mat::zeros(p.points1.rows, 1, CV_8U);
            for (size_t i = 0; i < idx.size(); ++i)
                e.inliers.at<uchar>(idx[i]) = mask.at<uchar>(static_cast<int>(i)) ? 1 : 0;
            e.numInliers = countNonZero(e.inliers);
            e.threshold = info.threshold;
            if (p.camera1 == p.camera2) {
                try {
                    e.translation =
                        selectOmniMotion(E, q1, q2, lens, 3 * std::max(info.noiseSigma, 0.1), mask).motion !=
                        OMNI_MOTION_ROTATION;
                } catch (const cv::Exception&) {
                    e.translation = true; // too few inliers to tell
                }
            }
            e.valid = true;
        } catch (const cv::Exception&) {
            // a pair the paper's estimate cannot hold does not initialise
        }
    }
    return est;
}

namespace {

/** The motion of ray pairs r2 ~ R r1 + t: with translation, E by the 8-point algorithm (or the given one), the pose by
cheirality and t again with R held; without, the rotation of the rays (Procrustes), t = 0. False where it fails. */
bool motionOfRays(const std::vector<Vec3d>& r1, const std::vector<Vec3d>& r2, bool translation, Matx33d& R, Vec3d& t,
                  const Matx33d* givenE = nullptr)
{
    const int n = static_cast<int>(r1.size());
    if (n < 8)
        return false;
    if (!translation) {
        Matx33d M = Matx33d::zeros();
        for (int i = 0; i < n; ++i)
            M += r2[i] * r1[i].t();
        R = nearestRotation(M);
        t = Vec3d(0, 0, 0);
        return true;
    }
    std::vector<int> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    Matx33d E;
    if (givenE)
        E = *givenE;
    else if (!essentialFromRays(r1.data(), r2.data(), idx.data(), n, E))
        return false;
    if (poseFromEssential(E, r1.data(), r2.data(), n, nullptr, R, t, nullptr) < std::min(n, 8))
        return false;
    // The translation again with R held: m2 . (t x R m1) = 0, i.e. t . (R m1 x m2) = 0, the smallest singular vector
    // of those normals (three unknowns instead of the eight of E: the short baselines of a rig leave E's translation
    // poorly conditioned), its sign the one more points lie in front of.
    Matx33d N = Matx33d::zeros();
    for (int i = 0; i < n; ++i) {
        const Vec3d q = (R * r1[i]).cross(r2[i]);
        N += q * q.t();
    }
    Matx33d U, Vt;
    Vec3d w;
    SVD::compute(N, w, U, Vt);
    const Vec3d tl(Vt(2, 0), Vt(2, 1), Vt(2, 2));
    int front = 0;
    for (int i = 0; i < n; ++i) {
        double d1, d2;
        if (triangulateDepths(r1[i], r2[i], R, tl, d1, d2))
            front += (d1 > 0 && d2 > 0) - (d1 < 0 && d2 < 0);
    }
    t = front >= 0 ? tl : -tl;
    return true;
}

/** Radians per pixel of lens l at pixel u (ray m): the mean of the angles between m and the rays one pixel away,
towards the centre and across the radius; 0 where neither has a ray. */
double anglePerPixel(const OmniCamera& l, const Point2d& u, const Vec3d& m)
{
    Point2d d = u - l.center;
    const double n = std::hypot(d.x, d.y);
    d = n > 1e-9 ? d * (1.0 / n) : Point2d(1, 0);
    double sum = 0;
    int count = 0;
    for (const Point2d& step : {d, Point2d(-d.y, d.x)}) {
        Vec3d q;
        if (l.pixelToRay(u - step, q)) {
            sum += std::atan2(norm(m.cross(q)), m.dot(q));
            ++count;
        }
    }
    return count ? sum / count : 0;
}

/** The inlier rays of pair k through the lenses l1, l2; with perPixel2, the second view's radians per pixel at each
(anglePerPixel). */
void inlierRays(const RigPair& p, const Mat& inliers, const OmniCamera& l1, const OmniCamera& l2,
                std::vector<Vec3d>& r1, std::vector<Vec3d>& r2, std::vector<double>* perPixel2 = nullptr)
{
    r1.clear();
    r2.clear();
    if (perPixel2)
        perPixel2->clear();
    for (int n = 0; n < p.points1.rows; ++n) {
        Vec3d m1, m2;
        const Point2d u2(p.points2.at<double>(n, 0), p.points2.at<double>(n, 1));
        if (inliers.at<uchar>(n) && l1.pixelToRay(Point2d(p.points1.at<double>(n, 0), p.points1.at<double>(n, 1)), m1) &&
            l2.pixelToRay(u2, m2)) {
            r1.push_back(m1);
            r2.push_back(m2);
            if (perPixel2)
                perPixel2->push_back(anglePerPixel(l2, u2, m2));
        }
    }
}

bool validLens(const OmniCamera& c)
{
    try {
        c.validate();
        return true;
    } catch (const cv::Exception&) {
        return false;
    }
}

//! Pixels: the epipolar errors of a lens's consensus (pairCost) are truncated here.
const double kConsensusTruncation = 3.0;

/** How badly the lenses l1, l2 explain pair k: its motion again on its inlier rays (motionOfRays), then every
inlier's angle from its epipolar plane (from R m1 without translation) in pixels of the second view through l2 (the
angle over l2's radians per pixel there), squared and truncated at kConsensusTruncation; an inlier without a ray
counts at the truncation. In pixels of the candidate lens, not of one angle per pixel for the whole view field: a
lens that crowds the rays near the axis shrinks every angle there, and must not explain the matches better for it
(docs/benchmarks.md, "Choices in the code"). */
double pairCost(const RigInput& in, int k, const RigPairEstimate& e, const OmniCamera& l1, const OmniCamera& l2)
{
    std::vector<Vec3d> r1, r2;
    std::vector<double> perPixel2;
    inlierRays(in.pairs[k], e.inliers, l1, l2, r1, r2, &perPixel2);
    const double cap = kConsensusTruncation * kConsensusTruncation;
    const double missing = (e.numInliers - static_cast<double>(r1.size())) * cap;
    Matx33d R;
    Vec3d t;
    if (!motionOfRays(r1, r2, e.translation, R, t))
        return e.numInliers * cap;
    double cost = missing;
    for (size_t i = 0; i < r1.size(); ++i) {
        const Vec3d Rm = R * r1[i];
        double s;
        if (e.translation) {
            const Vec3d nrm = t.cross(Rm);
            s = norm(nrm) > 0 ? std::abs(r2[i].dot(nrm)) / norm(nrm) : 1.0;
        } else {
            s = Rm.dot(r2[i]) > 0 ? norm(Rm.cross(r2[i])) : 1.0;
        }
        const double px = perPixel2[i] > 0 ? std::asin(std::min(s, 1.0)) / perPixel2[i] : kConsensusTruncation;
        cost += std::min(px * px, cap);
    }
    return cost;
}

} // namespace

std::vector<OmniCamera> initialLenses(const RigInput& in, const std::vector<RigPairEstimate>& est, bool shared)
{
    const int C = static_cast<int>(in.cameras.size());
    std::vector<std::vector<int>> own(C), cross(C);
    std::vector<int> all;
    for (size_t k = 0; k < est.size(); ++k) {
        if (!est[k].valid)
            continue;
        const RigPair& p = in.pairs[k];
        all.push_back(static_cast<int>(k));
        if (p.camera1 == p.camera2) {
            own[p.camera1].push_back(static_cast<int>(k));
        } else {
            cross[p.camera1].push_back(static_cast<int>(k));
            cross[p.camera2].push_back(static_cast<int>(k));
        }
    }
    std::vector<OmniCamera> lenses(C);
    for (int c = 0; c < C; ++c) {
        const OmniCamera& v = in.cameras[c];
        lenses[c] = oneParameterLens(v, 0);
        const std::vector<int>& ks = shared ? all : !own[c].empty() ? own[c] : cross[c];
        if (ks.empty())
            continue;
        // The paper's one-parameter lens (section 3): the view angle of the view field, b from a pair. The candidates:
        // every pair's b and their median; the one whose lens explains these pairs best (pairCost, every camera of a
        // pair with the candidate in units of its own radius). A pair's lens can be far off where its motion does not
        // determine it (a translation along the axis keeps every radial line: any radial lens fits it), so the median
        // of a few pairs is not enough.
        std::vector<double> betas;
        for (int k : ks)
            betas.push_back(est[k].beta);
        betas.push_back(median(betas));
        std::sort(betas.begin(), betas.end());
        double best = std::numeric_limits<double>::infinity(); // the first of the least costs wins
        for (double beta : betas) {
            std::vector<OmniCamera> cand(C);
            for (int d = 0; d < C; ++d)
                cand[d] = oneParameterLens(in.cameras[d], beta);
            double cost = 0;
            for (int k : ks) {
                const RigPair& p = in.pairs[k];
                if (!validLens(cand[p.camera1]) || !validLens(cand[p.camera2])) {
                    cost = std::numeric_limits<double>::infinity();
                    break;
                }
                cost += pairCost(in, k, est[k], cand[p.camera1], cand[p.camera2]);
            }
            if (cost < best) {
                best = cost;
                lenses[c] = cand[c];
            }
        }
    }
    return lenses;
}

void reestimateMotions(const RigInput& in, const std::vector<OmniCamera>& lenses, std::vector<RigPairEstimate>& est,
                       const RobustOptions& robust)
{
    // One threshold: the given one, or the median of the pairs' (a pair's own follows the noise of its own lens's fit).
    std::vector<double> thresholds;
    for (const RigPairEstimate& e : est)
        if (e.valid && e.threshold > 0)
            thresholds.push_back(e.threshold);
    const double threshold = robust.threshold != THRESHOLD_AUTO ? robust.threshold
                             : thresholds.empty()               ? 1.0
                                                                : std::max(median(thresholds), 0.3);
    for (size_t k = 0; k < est.size(); ++k) {
        RigPairEstimate& e = est[k];
        if (!e.valid)
            continue;
        const RigPair& p = in.pairs[k];
        const OmniCamera& l1 = lenses[p.camera1];
        const OmniCamera& l2 = lenses[p.camera2];
        Matx33d E_;
        bool haveE = false;
        if (e.translation) {
            // The inliers again, robustly, through the lenses: the first view's lens for both views (the second's
            // points carried into it by their rays), 8-point RANSAC on the rays at the pair's threshold.
            Mat q1, q2;
            std::vector<int> idx;
            for (int n = 0; n < p.points1.rows; ++n) {
                if (!in.usable[k].at<uchar>(n))
                    continue;
                const Point2d u1(p.points1.at<double>(n, 0), p.points1.at<double>(n, 1));
                Point2d u2(p.points2.at<double>(n, 0), p.points2.at<double>(n, 1));
                Vec3d m1, m2;
                if (!l1.pixelToRay(u1, m1) || !l2.pixelToRay(u2, m2) || (p.camera1 != p.camera2 && !l1.rayToPixel(m2, u2)))
                    continue;
                q1.push_back(Mat(Matx12d(u1.x, u1.y)));
                q2.push_back(Mat(Matx12d(u2.x, u2.y)));
                idx.push_back(n);
            }
            Mat mask;
            haveE = false;
            if (q1.rows >= 8) {
                try {
                    RobustOptions pairRobust = robust;
                    pairRobust.threshold = threshold;
                    pairRobust.seed += k;
                    const Mat E = findEssentialWithLens(q1, q2, l1, pairRobust, mask);
                    if (!E.empty() && countNonZero(mask) >= 8) {
                        E_ = Matx33d(E);
                        haveE = true;
                        e.inliers = Mat::zeros(p.points1.rows, 1, CV_8U);
                        for (size_t i = 0; i < idx.size(); ++i)
                            e.inliers.at<uchar>(idx[i]) = mask.at<uchar>(static_cast<int>(i)) ? 1 : 0;
                        e.numInliers = countNonZero(e.inliers);
                    }
                } catch (const cv::Exception&) {
                    // keep the inliers of findOmniEssential
                }
            }
        }
        std::vector<Vec3d> r1, r2;
        inlierRays(p, e.inliers, l1, l2, r1, r2);
        e.valid = motionOfRays(r1, r2, e.translation, e.R, e.t, haveE ? &E_ : nullptr);
    }
}

std::vector<uchar> camerasLinkedToFirst(const RigInput& in, const std::vector<RigPairEstimate>& est)
{
    const int C = static_cast<int>(in.cameras.size());
    std::vector<uchar> linked(C, 0);
    linked[0] = 1;
    for (bool grew = true; grew;) {
        grew = false;
        for (size_t k = 0; k < est.size(); ++k) {
            const RigPair& p = in.pairs[k];
            if (!est[k].valid || p.camera1 == p.camera2 || p.frame1 != p.frame2 ||
                linked[p.camera1] == linked[p.camera2])
                continue;
            linked[p.camera1] = linked[p.camera2] = 1;
            grew = true;
        }
    }
    return linked;
}

namespace {

/** What the initial poses are found from, and the poses found so far: the valid pairs between posed cameras, split
into those of one instant between two cameras (cross) and those of one camera over time (own). */
struct PoseGraph {
    const RigInput& in;
    const std::vector<RigPairEstimate>& est;
    const std::vector<uchar>& posed;
    double baseline;
    int C, F;
    std::vector<int> cross, own;
    RigPoses out;
};

/** Rotations of the cameras in the rig: R_c2 = R R_c1 for a pair of one instant; the pairs split into cross and own. */
void rotationsOfCameras(PoseGraph& g)
{
    std::vector<RotationEdge> camEdges;
    for (size_t k = 0; k < g.est.size(); ++k) {
        const RigPair& p = g.in.pairs[k];
        if (!g.est[k].valid || !g.posed[p.camera1] || !g.posed[p.camera2])
            continue;
        if (p.camera1 != p.camera2 && p.frame1 == p.frame2) {
            camEdges.push_back({p.camera1, p.camera2, g.est[k].R, static_cast<double>(g.est[k].numInliers)});
            g.cross.push_back(static_cast<int>(k));
        } else if (p.camera1 == p.camera2) {
            g.own.push_back(static_cast<int>(k));
        }
    }
    averageRotations(g.C, {0}, camEdges, g.out.R_cr);
}

/** Rotations of the rig at the frames: R_c R_f2 = R R_c R_f1 for a pair of camera c over time, every observed frame a
root of its own component. */
void rotationsOfFrames(PoseGraph& g)
{
    std::vector<RotationEdge> frameEdges;
    for (int k : g.own) {
        const RigPair& p = g.in.pairs[k];
        const Matx33d& Rc = g.out.R_cr[p.camera1];
        frameEdges.push_back({p.frame1, p.frame2, Rc.t() * g.est[k].R * Rc, static_cast<double>(g.est[k].numInliers)});
    }
    std::vector<uchar> observed(g.F, 0);
    for (const RigPair& p : g.in.pairs)
        if (g.posed[p.camera1] && g.posed[p.camera2])
            observed[p.frame1] = observed[p.frame2] = 1;
    std::vector<int> roots;
    for (int f = 0; f < g.F; ++f)
        if (observed[f])
            roots.push_back(f);
    g.out.frameRoot = averageRotations(g.F, roots, frameEdges, g.out.R_rw);
}

/** The cameras' centres O_c in the rig: d x (O_c1 - O_c2) = 0 with d = R_c2' t (one instant), O_0 = 0, by the
smallest singular vector; scaled to the baseline, its sign the one the pairs' translations vote for. Sets t_cr. */
std::vector<Vec3d> centresOfCameras(PoseGraph& g)
{
    const int C = g.C;
    std::vector<int> var(C, -1);
    int nv = 0;
    for (int c = 1; c < C; ++c)
        if (g.posed[c])
            var[c] = nv++;
    std::vector<Vec3d> O(C, Vec3d(0, 0, 0));
    if (nv > 0) {
        Mat A = Mat::zeros(3 * static_cast<int>(g.cross.size()), 3 * nv, CV_64F);
        for (size_t i = 0; i < g.cross.size(); ++i) {
            const RigPair& p = g.in.pairs[g.cross[i]];
            const Matx33d S =
                skew(g.out.R_cr[p.camera2].t() * g.est[g.cross[i]].t) * std::sqrt(g.est[g.cross[i]].numInliers);
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) {
                    if (var[p.camera1] >= 0)
                        A.at<double>(3 * static_cast<int>(i) + r, 3 * var[p.camera1] + c) += S(r, c);
                    if (var[p.camera2] >= 0)
                        A.at<double>(3 * static_cast<int>(i) + r, 3 * var[p.camera2] + c) -= S(r, c);
                }
        }
        Mat w, u, vt;
        SVD::compute(A, w, u, vt, SVD::FULL_UV);
        const Mat x = vt.row(vt.rows - 1);
        for (int c = 1; c < C; ++c)
            if (var[c] >= 0)
                O[c] = Vec3d(x.at<double>(3 * var[c]), x.at<double>(3 * var[c] + 1), x.at<double>(3 * var[c] + 2));
        int scaleCam = g.posed.size() > 1 && g.posed[1] ? 1 : -1;
        for (int c = 1; c < C && scaleCam < 0; ++c)
            if (g.posed[c])
                scaleCam = c;
        double vote = 0;
        for (int k : g.cross) {
            const RigPair& p = g.in.pairs[k];
            vote += (g.out.R_cr[p.camera2].t() * g.est[k].t).dot(O[p.camera1] - O[p.camera2]);
        }
        const double s = (vote < 0 ? -1 : 1) * g.baseline / std::max(norm(O[scaleCam]), 1e-12);
        for (Vec3d& o : O)
            o *= s;
    }
    g.out.t_cr.resize(C);
    for (int c = 0; c < C; ++c)
        g.out.t_cr[c] = -(g.out.R_cr[c] * O[c]);
    return O;
}

/** The normal equations N x = g of the rig's centres O_f (fvar: a frame's variable, -1 for the roots, held at 0). */
struct FrameCentreSystem {
    const std::vector<int>& fvar;
    Mat N, g;

    /** The rows S (O_f1 - O_f2) = rhs added to the normal equations. */
    void addRows(const Matx33d& S, const Vec3d& rhs, int f1, int f2)
    {
        const Matx33d StS = S.t() * S;
        const Vec3d Str = S.t() * rhs;
        const int v[2] = {fvar[f1], fvar[f2]};
        const double sg[2] = {1, -1};
        for (int i = 0; i < 2; ++i) {
            if (v[i] < 0)
                continue;
            for (int r = 0; r < 3; ++r) {
                g.at<double>(3 * v[i] + r) += sg[i] * Str[r];
                for (int j = 0; j < 2; ++j)
                    if (v[j] >= 0)
                        for (int c = 0; c < 3; ++c)
                            N.at<double>(3 * v[i] + r, 3 * v[j] + c) += sg[i] * sg[j] * StS(r, c);
            }
        }
    }
};

/** The rig's centres O_f in the world: d x (O_f1 - O_f2 + k) = 0, k = (R_f1' - R_f2') O_c, d = (R_c R_f2)' t for a
pair of camera c over time, least squares with the roots at 0; and a weak step of baseline along d (1e-3 of the
weight) where the rig's rotation leaves the length of a step undetermined (a translation of the rig). Sets t_rw. */
void centresOfFrames(PoseGraph& g, const std::vector<Vec3d>& O)
{
    const int F = g.F;
    RigPoses& out = g.out;
    std::vector<int> fvar(F, -1);
    int nf = 0;
    for (int f = 0; f < F; ++f)
        if (out.frameRoot[f] >= 0 && out.frameRoot[f] != f)
            fvar[f] = nf++;
    std::vector<Vec3d> Of(F, Vec3d(0, 0, 0));
    if (nf > 0) {
        FrameCentreSystem sys{fvar, Mat::zeros(3 * nf, 3 * nf, CV_64F), Mat::zeros(3 * nf, 1, CV_64F)};
        for (int k : g.own) {
            const RigPair& p = g.in.pairs[k];
            const int c = p.camera1, f1 = p.frame1, f2 = p.frame2;
            if (out.frameRoot[f1] < 0 || out.frameRoot[f1] != out.frameRoot[f2])
                continue;
            const Vec3d kk = (out.R_rw[f1].t() - out.R_rw[f2].t()) * O[c];
            const Vec3d d = (out.R_cr[c] * out.R_rw[f2]).t() * g.est[k].t;
            const double w = std::sqrt(g.est[k].numInliers);
            if (g.est[k].translation) {
                const Matx33d S = skew(d) * w;
                sys.addRows(S, -(S * kk), f1, f2);
            }
            const double weak = 1e-3 * w, step = g.est[k].translation ? g.baseline : 0.0;
            sys.addRows(Matx33d::eye() * weak, (step * d - kk) * weak, f1, f2);
        }
        Mat x;
        solve(sys.N, sys.g, x, DECOMP_SVD);
        for (int f = 0; f < F; ++f)
            if (fvar[f] >= 0)
                Of[f] = Vec3d(x.at<double>(3 * fvar[f]), x.at<double>(3 * fvar[f] + 1), x.at<double>(3 * fvar[f] + 2));
    }
    out.t_rw.resize(F);
    for (int f = 0; f < F; ++f)
        out.t_rw[f] = -(out.R_rw[f] * Of[f]);
}

/** How well the poses move every camera along its pairs over time: the cosines between each pair's translation and the
one the poses give it, weighted by the pair's inliers, summed over the pairs with translation. */
double motionAgreement(const PoseGraph& g, const RigPoses& poses)
{
    double sum = 0;
    for (int k : g.own) {
        const RigPair& p = g.in.pairs[k];
        const RigPairEstimate& e = g.est[k];
        if (!e.translation || poses.frameRoot[p.frame1] < 0 || poses.frameRoot[p.frame1] != poses.frameRoot[p.frame2])
            continue;
        const int c = p.camera1;
        const Matx33d R1 = poses.R_cr[c] * poses.R_rw[p.frame1], R2 = poses.R_cr[c] * poses.R_rw[p.frame2];
        const Vec3d t1 = poses.R_cr[c] * poses.t_rw[p.frame1] + poses.t_cr[c];
        const Vec3d t2 = poses.R_cr[c] * poses.t_rw[p.frame2] + poses.t_cr[c];
        const Vec3d t = t2 - R2 * R1.t() * t1;
        if (norm(t) > 0)
            sum += e.numInliers * t.dot(e.t) / (norm(t) * norm(e.t));
    }
    return sum;
}

} // namespace

RigPoses initialRigPoses(const RigInput& in, const std::vector<RigPairEstimate>& est, const std::vector<uchar>& posed,
                         double baseline)
{
    PoseGraph g{in, est, posed, baseline, static_cast<int>(in.cameras.size()), in.numFrames, {}, {}, {}};
    g.out.cameraPosed = posed;
    rotationsOfCameras(g);
    rotationsOfFrames(g);
    std::vector<Vec3d> O = centresOfCameras(g);
    // The vote of the pairs of one instant can be wrong: a match slid along its epipolar curve passes every epipolar
    // test, and for two cameras back to back every meridian is one, so repeated texture along the rims' meridians
    // (slid matches in front of the mirrored rig) can outnumber the true matches of the narrow overlap. The adjustment
    // cannot cross from one sign to the other (the scale camera's centre stays on its sphere). Where the rig turns
    // between frames, each camera's lever arm about camera 0 moves it along its own pairs' translations with the
    // right sign only.
    RigPoses mirrored = g.out;
    for (int c = 0; c < g.C; ++c) {
        O[c] = -O[c];
        mirrored.t_cr[c] = -mirrored.t_cr[c];
    }
    std::swap(g.out, mirrored);
    centresOfFrames(g, O);
    std::swap(g.out, mirrored);
    for (Vec3d& o : O)
        o = -o;
    centresOfFrames(g, O);
    // The mirror where it moves the cameras along their translations clearly better (by a tenth of the pairs' weight).
    double weight = 0;
    for (int k : g.own)
        weight += g.est[k].translation ? g.est[k].numInliers : 0;
    if (motionAgreement(g, mirrored) > motionAgreement(g, g.out) + 0.1 * weight)
        return mirrored;
    return g.out;
}

} // namespace detail
} // namespace omni
} // namespace cv
