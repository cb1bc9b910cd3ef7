// Shared helpers of the libFuzzer harnesses: a contract check that aborts (so that libFuzzer records the input)
// when a function returns instead of throwing but its result breaks the documented contract.
#ifndef CVOMNI_FUZZ_COMMON_HPP
#define CVOMNI_FUZZ_COMMON_HPP

#include <fuzzer/FuzzedDataProvider.h>
#include <opencv2/core.hpp>

#include <cstdio>
#include <cstdlib>
#include <limits>

#define FUZZ_CHECK(cond, what)                                                                            \
    do {                                                                                                  \
        if (!(cond)) {                                                                                    \
            std::fprintf(stderr, "fuzz contract violated at %s:%d: %s (%s)\n", __FILE__, __LINE__, what, \
                         #cond);                                                                          \
            std::abort();                                                                                 \
        }                                                                                                 \
    } while (0)

namespace cvomni_fuzz {

/** A double from the bytes, the awkward ones (NaN, +-inf, 0, 1e300, 1e-300) half of the time. */
inline double anyDouble(FuzzedDataProvider& fdp)
{
    switch (fdp.ConsumeIntegralInRange<int>(0, 9)) {
    case 0: return std::numeric_limits<double>::quiet_NaN();
    case 1: return std::numeric_limits<double>::infinity();
    case 2: return -std::numeric_limits<double>::infinity();
    case 3: return 0.0;
    case 4: return 1e300;
    case 5: return 1e-300;
    default: return fdp.ConsumeFloatingPoint<double>();
    }
}

inline bool allFinite(const cv::Mat& m)
{
    return m.empty() || cv::checkRange(m, true, nullptr, -1e300, 1e300);
}

} // namespace cvomni_fuzz

#endif
