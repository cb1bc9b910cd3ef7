// libFuzzer harness of omni_calibrate's image path: bytes -> the checks before decoding (image_limits.hpp) ->
// cv::imdecode exactly as omni_calibrate reads a file
// (IMREAD_ANYDEPTH | IMREAD_ANYCOLOR, EXR enabled), then detectViewField on what decodes (any depth, 1-4
// channels), as omni_calibrate's stage 2 does. Truncated or corrupt PNG/JPEG/EXR/TIFF must give an empty Mat,
// a cv::Exception, or a view field inside sensible bounds; never a crash, a hang or a NaN centre.
#include "fuzz_common.hpp"

#include "image_limits.hpp"
#include "opencv2/omni/view_field.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <unistd.h>

extern "C" int LLVMFuzzerInitialize(int*, char*** argv)
{
    // A corrupt header may announce a huge image (a 30000 x 30000 PNG of 167 bytes): keep decoding inside the
    // fuzzer's memory limit. OpenCV reads OPENCV_IO_MAX_IMAGE_PIXELS once, while libopencv_imgcodecs is loaded,
    // before this function runs; so when it is not set the harness sets it and starts itself again.
    if (!std::getenv("OPENCV_IO_MAX_IMAGE_PIXELS")) {
        setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "4194304", 1);
        execv("/proc/self/exe", *argv);
        std::perror("fuzz_image_load: cannot restart itself with OPENCV_IO_MAX_IMAGE_PIXELS set");
        std::abort();
    }
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);  // as omni_calibrate's main(); OpenCV reads this one lazily
    cv::setNumThreads(1);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    if (size == 0)
        return 0;
    // omni_calibrate checks the file before OpenCV decodes it (image_limits.hpp: the size its header claims, an
    // OpenEXR header against the file, a PNG or JPEG cut short); the harness holds it to the fuzzer's memory.
    const std::vector<uchar> buf(data, data + size);
    try {
        cvomni::tools::checkImageBytes("input", buf, uint64_t(1) << 22);
    } catch (const cv::Exception&) {
        return 0;
    }
    cv::Mat img;
    try {
        img = cv::imdecode(buf, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    } catch (const cv::Exception&) {
        return 0;
    }
    if (img.empty() || img.total() > (1u << 20))
        return 0;  // omni_calibrate reports "cannot read"; the view-field detector is fuzzed on what decodes
    try {
        const cv::omni::ViewField vf = cv::omni::detectViewField(img);
        FUZZ_CHECK(std::isfinite(vf.center.x) && std::isfinite(vf.center.y), "finite centre");
        FUZZ_CHECK(std::isfinite(vf.radius) && vf.radius > 0, "positive finite radius");
        FUZZ_CHECK(std::fabs(cv::determinant(cv::Mat(vf.affine)) - 1.0) < 1e-6, "det A = 1");
    } catch (const cv::Exception&) {
    }
    return 0;
}
