// The robust triangulation of one track of a bundle adjustment: the linear point from the rays of its observations,
// the worst observation dropped while it is beyond the threshold or the point is behind a ray.
#ifndef OMNI_SRC_ADJUSTMENT_ROBUST_TRIANGULATION_HPP
#define OMNI_SRC_ADJUSTMENT_ROBUST_TRIANGULATION_HPP

#include "../triangulation.hpp"

#include <opencv2/core.hpp>

#include <cfloat>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** Triangulates the track of observations obsOfTrack: rayOf(k, m) gives the unit ray of observation k (false: it has
none), poseOf(k, R, t) its view's world-to-camera pose, errorOf(k, X) its reprojection error in pixels under the point X
(< 0: not computable). The worst observation is dropped while its error is above threshold or the point is behind a
ray, down to two. The point is rejected when its rays meet at less than minAngle (radians): its depth is not
determined and would make the reduced camera system near-singular (a point at infinity carries the lens and
rotations, but also no depth). Returns true with X and the observations kept (kept) on success. */
template <class RayOf, class PoseOf, class ErrorOf>
bool triangulateTrack(const std::vector<int>& obsOfTrack, RayOf rayOf, PoseOf poseOf, ErrorOf errorOf, double threshold,
                      double minAngle, Vec4d& X, std::vector<int>& kept)
{
    std::vector<int> act;
    std::vector<Vec3d> rays;
    for (int k : obsOfTrack) {
        Vec3d m;
        if (rayOf(k, m)) {
            act.push_back(k);
            rays.push_back(m);
        }
    }
    bool has = false;
    while (act.size() >= 2) {
        std::vector<Matx33d> Rs(act.size());
        std::vector<Vec3d> ts(act.size());
        for (size_t i = 0; i < act.size(); ++i)
            poseOf(act[i], Rs[i], ts[i]);
        Vec4d Xi;
        if (!triangulateRays(rays.data(), Rs.data(), ts.data(), static_cast<int>(act.size()), Xi))
            break;
        X = Xi;
        has = true;
        int worst = -1;
        double worstErr = -1;
        bool bad = false;
        for (size_t i = 0; i < act.size(); ++i) {
            const double e = errorOf(act[i], X);
            if (e < 0 || e > worstErr) {
                worstErr = e < 0 ? DBL_MAX : e;
                worst = static_cast<int>(i);
            }
            // The point must be in front of every ray that sees it.
            if (rays[i].dot(Rs[i] * Vec3d(X[0], X[1], X[2]) + ts[i] * X[3]) <= 0)
                bad = true;
        }
        if (triangulationAngle(Rs.data(), ts.data(), static_cast<int>(act.size()), X) < minAngle) {
            has = false;
            break;
        }
        if (worstErr <= threshold && !bad)
            break;
        has = false;
        if (act.size() == 2)
            break;
        act.erase(act.begin() + worst);
        rays.erase(rays.begin() + worst);
    }
    if (has)
        kept = act;
    return has;
}

/** Drops the tracks with fewer than minTrackLength observations in use: hasX[t] = 0 and their observations out of
use. */
inline void dropShortTracks(const std::vector<std::vector<int>>& trackObs, int minTrackLength, std::vector<uchar>& hasX,
                            std::vector<uchar>& use)
{
    for (size_t t = 0; t < trackObs.size(); ++t) {
        int n = 0;
        for (int k : trackObs[t])
            n += use[k];
        if (n < minTrackLength) {
            hasX[t] = 0;
            for (int k : trackObs[t])
                use[k] = 0;
        }
    }
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
