// Shared helpers of the libFuzzer harnesses: a contract check that aborts (so that libFuzzer records the input)
// when a function returns instead of throwing but its result breaks the documented contract.
#ifndef CVOMNI_FUZZ_COMMON_HPP
#define CVOMNI_FUZZ_COMMON_HPP

#include <opencv2/core.hpp>

#include <cstdio>
#include <cstdlib>

#define FUZZ_CHECK(cond, what)                                                                            \
    do {                                                                                                  \
        if (!(cond)) {                                                                                    \
            std::fprintf(stderr, "fuzz contract violated at %s:%d: %s (%s)\n", __FILE__, __LINE__, what, \
                         #cond);                                                                          \
            std::abort();                                                                                 \
        }                                                                                                 \
    } while (0)

namespace cvomni_fuzz {

inline bool allFinite(const cv::Mat& m)
{
    return m.empty() || cv::checkRange(m, true, nullptr, -1e300, 1e300);
}

} // namespace cvomni_fuzz

#endif
