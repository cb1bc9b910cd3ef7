// libFuzzer harness of polyeig: arbitrary n x n matrices (n = 1..8) with entries from the bytes, including NaN,
// inf, zero, huge and tiny values, an overall scale per matrix (1e-300 .. 1e300), CV_32F or CV_64F, and
// mismatched sizes. Contract: a cv::Exception, or 2n eigenvalues (finite, or (inf, 0) for infinite ones) with
// unit-norm eigenvectors of finite entries.
#include "fuzz_common.hpp"

#include "opencv2/omni/polyeig.hpp"

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <limits>

namespace {

double entry(FuzzedDataProvider& fdp)
{
    switch (fdp.ConsumeIntegralInRange<int>(0, 15)) {
    case 0: return std::numeric_limits<double>::quiet_NaN();
    case 1: return std::numeric_limits<double>::infinity();
    case 2: return std::numeric_limits<double>::denorm_min();
    case 3: case 4: case 5: return 0.0;
    case 6: return 1.0;
    case 7: return -1.0;
    case 8: return std::numeric_limits<double>::max();
    case 9: return fdp.ConsumeFloatingPoint<double>();
    default: return fdp.ConsumeFloatingPointInRange<double>(-10.0, 10.0);
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    FuzzedDataProvider fdp(data, size);
    const int n = fdp.ConsumeIntegralInRange<int>(1, 8);
    const bool single = fdp.ConsumeBool();
    const bool mismatch = fdp.ConsumeIntegralInRange<int>(0, 15) == 0;
    const bool wantVectors = fdp.ConsumeBool();
    cv::Mat A[3];
    for (int i = 0; i < 3; ++i) {
        const int rows = (mismatch && i == 2) ? n + 1 : n;
        const double scale = std::pow(10.0, fdp.ConsumeIntegralInRange<int>(-300, 300) * (fdp.ConsumeBool() ? 1 : 0));
        A[i].create(rows, n, CV_64F);
        for (int r = 0; r < rows; ++r)
            for (int c = 0; c < n; ++c)
                A[i].at<double>(r, c) = entry(fdp) * scale;
        if (single)
            A[i].convertTo(A[i], CV_32F);
    }
    cv::Mat ev, V;
    try {
        if (wantVectors)
            cv::omni::polyeig(A[0], A[1], A[2], ev, V);
        else
            cv::omni::polyeig(A[0], A[1], A[2], ev);
    } catch (const cv::Exception&) {
        return 0;
    }
    FUZZ_CHECK(!mismatch, "mismatched sizes accepted");
    FUZZ_CHECK(ev.rows == 2 * n && ev.cols == 1 && ev.type() == CV_64FC2, "eigenvalues are 2n x 1 CV_64FC2");
    for (int k = 0; k < 2 * n; ++k) {
        const cv::Vec2d l = ev.at<cv::Vec2d>(k);
        const bool finite = std::isfinite(l[0]) && std::isfinite(l[1]);
        const bool infinite = std::isinf(l[0]) && l[1] == 0;
        FUZZ_CHECK(finite || infinite, "eigenvalue finite or (inf, 0), never NaN");
    }
    if (wantVectors) {
        FUZZ_CHECK(V.rows == n && V.cols == 2 * n && V.type() == CV_64FC2, "eigenvectors n x 2n CV_64FC2");
        FUZZ_CHECK(cvomni_fuzz::allFinite(V), "eigenvectors finite");
        for (int k = 0; k < 2 * n; ++k) {
            const double len = cv::norm(V.col(k));
            FUZZ_CHECK(std::fabs(len - 1.0) < 1e-6, "unit-norm eigenvectors");
        }
    }
    return 0;
}
