// recoverOmniPose: the four decompositions of E = [t]x R and cheirality along rays that may point backwards.
#include "opencv2/omni/essential.hpp"
#include "essential_input.hpp"
#include "recover_omni_pose.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

bool essentialDecompositions(const Matx33d& E, Matx33d& Ra, Matx33d& Rb, Vec3d& t)
{
    Matx33d U, Vt;
    Vec3d w;
    SVD::compute(E, w, U, Vt, SVD::FULL_UV);
    if (!(w[0] > 0) || !(w[1] > 1e-6 * w[0]) || !std::isfinite(w[0]))
        return false;
    if (determinant(U) < 0)
        U = -U;
    if (determinant(Vt) < 0)
        Vt = -Vt;
    const Matx33d W(0, -1, 0, 1, 0, 0, 0, 0, 1);
    Ra = U * W * Vt;
    Rb = U * W.t() * Vt;
    t = Vec3d(U(0, 2), U(1, 2), U(2, 2));
    return true;
}

int poseFromEssential(const Matx33d& E, const Vec3d* rays1, const Vec3d* rays2, int n, const uchar* use,
                      Matx33d& Rout, Vec3d& tout, uchar* inFront)
{
    Matx33d Ra, Rb;
    Vec3d u3;
    if (!essentialDecompositions(E, Ra, Rb, u3))
        return -1;
    const Matx33d Rs[4] = {Ra, Ra, Rb, Rb};
    const Vec3d ts[4] = {u3, -u3, u3, -u3};
    // R: of Ra and Rb, the one whose better sign of t puts most points in front (the twisted pair puts few: its
    // rays disagree by a half turn about t). The sign of t: a vote of the points, each weighted by its parallax
    // sin(beta) / sin(kFullVoteParallax), at most 1, beta the angle between R p and q. The sign of a depth
    // triangulated from near-parallel rays (points far away, the small baselines of a turntable) is decided by
    // noise and by the lens error, which is systematic and can push most far points to one side; counted as a
    // vote each they flipped t (160-175 degrees of translation error on rendered turntables). For a given R,
    // the depths under -t are those under t negated, so the points that pass for one sign fail for the other.
    const double kFullVote = std::sin(0.5 * CV_PI / 180); // parallax of a full vote: 0.5 degrees
    int best = -1, bestCount = -1;
    for (int r = 0; r < 2; ++r) {
        int count[2] = {0, 0};
        double vote[2] = {0, 0};
        for (int i = 0; i < n; ++i) {
            if (use && !use[i])
                continue;
            double d1, d2;
            for (int s = 0; s < 2; ++s) {
                const int k = 2 * r + s;
                if (triangulateDepths(rays1[i], rays2[i], Rs[k], ts[k], d1, d2) && d1 > 0 && d2 > 0) {
                    ++count[s];
                    vote[s] += std::min(1.0, norm((Rs[k] * rays1[i]).cross(rays2[i])) / kFullVote);
                }
            }
        }
        const int s = vote[1] > vote[0] || (vote[1] == vote[0] && count[1] > count[0]) ? 1 : 0;
        if (std::max(count[0], count[1]) > bestCount) {
            bestCount = std::max(count[0], count[1]);
            best = 2 * r + s;
        }
    }
    {
        // The number that pass for the chosen pose (not the larger count of the two signs).
        int count = 0;
        for (int i = 0; i < n; ++i) {
            double d1, d2;
            count += (!use || use[i]) && triangulateDepths(rays1[i], rays2[i], Rs[best], ts[best], d1, d2) &&
                     d1 > 0 && d2 > 0;
        }
        bestCount = count;
    }
    Rout = Rs[best];
    tout = ts[best];
    if (inFront) {
        for (int i = 0; i < n; ++i) {
            double d1, d2;
            inFront[i] = (!use || use[i]) && triangulateDepths(rays1[i], rays2[i], Rout, tout, d1, d2) &&
                                 d1 > 0 && d2 > 0
                             ? 1
                             : 0;
        }
    }
    return bestCount;
}

} // namespace detail

int recoverOmniPose(InputArray E_, InputArray points1, InputArray points2, const OmniCamera& camera,
                    OutputArray R_, OutputArray t_, InputOutputArray mask)
{
    const Matx33d E = detail::essentialArgument(E_);
    camera.validate();
    Mat p1, p2;
    detail::pointPairArguments(points1, points2, p1, p2);
    const int n = p1.rows;
    if (n < 1)
        CV_Error(Error::StsBadArg, "recoverOmniPose needs at least one correspondence (got 0)");
    // The inliers to use (all when the mask is empty or not given).
    std::vector<uchar> use = detail::maskArgument(mask.needed() ? mask : noArray(), n);
    std::vector<Vec3d> r1(n), r2(n);
    for (int i = 0; i < n; ++i) {
        const bool ok1 = camera.pixelToRay(Point2d(p1.at<double>(i, 0), p1.at<double>(i, 1)), r1[i]);
        const bool ok2 = camera.pixelToRay(Point2d(p2.at<double>(i, 0), p2.at<double>(i, 1)), r2[i]);
        if (!ok1 || !ok2)
            use[i] = 0;
    }
    Matx33d R;
    Vec3d t;
    std::vector<uchar> inFront(n, 0);
    const int count = detail::poseFromEssential(E, r1.data(), r2.data(), n, use.data(),
                                                R, t, inFront.data());
    if (count < 0)
        CV_Error(Error::StsBadArg, "E is not an essential matrix (it must have rank 2 with two non-zero "
                                   "singular values)");
    Mat(R).copyTo(R_);
    Mat(t).copyTo(t_);
    if (mask.needed()) {
        mask.create(n, 1, CV_8U);
        Mat(n, 1, CV_8U, inFront.data()).copyTo(mask.getMat());
    }
    return count;
}

} // namespace omni
} // namespace cv
