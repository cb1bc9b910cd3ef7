// Random vectors of the tests and benchmarks, drawn in a defined order. A function's arguments are evaluated in an
// unspecified order (GCC last to first, clang first to last), so cv::Vec3d(rng.gaussian(s), rng.gaussian(s),
// rng.gaussian(s)) draws other data under another compiler; these draw one value per statement, the last component
// first (the order GCC used when the tests' data were made).
#ifndef OMNI_TEST_RANDOM_DRAWS_HPP
#define OMNI_TEST_RANDOM_DRAWS_HPP

#include <opencv2/core.hpp>

namespace omni_test {

/** (x, y, z), each Gaussian of standard deviation sigma. */
inline cv::Vec3d gaussianVec3(cv::RNG& rng, double sigma)
{
    const double z = rng.gaussian(sigma), y = rng.gaussian(sigma), x = rng.gaussian(sigma);
    return cv::Vec3d(x, y, z);
}

/** (x, y), each Gaussian of standard deviation sigma. */
inline cv::Point2d gaussianPoint(cv::RNG& rng, double sigma)
{
    const double y = rng.gaussian(sigma), x = rng.gaussian(sigma);
    return cv::Point2d(x, y);
}

/** (x, y, z), each uniform in [lo[k], hi[k]). */
inline cv::Vec3d uniformVec3(cv::RNG& rng, const cv::Vec3d& lo, const cv::Vec3d& hi)
{
    const double z = rng.uniform(lo[2], hi[2]), y = rng.uniform(lo[1], hi[1]), x = rng.uniform(lo[0], hi[0]);
    return cv::Vec3d(x, y, z);
}

} // namespace omni_test

#endif
