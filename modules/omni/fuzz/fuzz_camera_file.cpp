// libFuzzer harness of the camera file readers (src/io): raw bytes read as each format (the first byte picks the
// format, or detection from the content), then every camera read is written again and read back.
// Contract: a reader throws cv::Exception or returns at least one camera whose params are finite and whose image size
// is in [0, 1e6]; a camera it returns and the format holds is written and reads back to the same model and params.
// A rig reader (cvomni, basalt, kalibr) throws or returns cameras with the same lenses and finite rigid motions, and
// the rig it returns is written and reads back with as many cameras.
#include "fuzz_common.hpp"

#include "io/camera_format.hpp"

#include <cmath>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    if (size < 1)
        return 0;
    const std::vector<cv::omni::io::CameraFormat>& formats = cv::omni::io::cameraFormats();
    const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
    const std::string path = "fuzz-input";
    const cv::omni::io::CameraFormat* f = nullptr;
    try {
        f = data[0] < formats.size() ? &formats[data[0]] : &cv::omni::io::detectCameraFormat(text, path);
    } catch (const cv::Exception&) {
        return 0;
    }
    std::vector<cv::omni::io::LensRecord> cams;
    try {
        cams = f->read(text, path);
    } catch (const cv::Exception&) {
        return 0;
    }
    FUZZ_CHECK(!cams.empty(), "a reader returned no camera without an error");
    for (const cv::omni::io::LensRecord& r : cams) {
        for (double p : r.params)
            FUZZ_CHECK(std::isfinite(p), "a non-finite parameter was read");
        FUZZ_CHECK(r.width >= 0 && r.width <= 1000000 && r.height >= 0 && r.height <= 1000000, "image size");
        const bool holds = f->models.empty() ||
                           std::find(f->models.begin(), f->models.end(), r.model) != f->models.end();
        FUZZ_CHECK(holds, "a reader returned a model its format does not hold");
        if (r.model == "mei" && f->name == "kalibr" && std::abs(r.params[3]) > 0)
            continue;  // Kalibr's omni has no skew (its reader never gives one)
        std::string again;
        try {
            again = f->write(r);
        } catch (const cv::Exception&) {
            // cvomni's own format takes any model name; the writer asserts the param count of the known ones.
            FUZZ_CHECK(f->name == "cvomni", "a camera the format read could not be written");
            continue;
        }
        std::vector<cv::omni::io::LensRecord> back;
        try {
            back = f->read(again, path);
        } catch (const cv::Exception& e) {
            std::fprintf(stderr, "%s\n", e.what());
            FUZZ_CHECK(false, "a written file did not read back");
        }
        FUZZ_CHECK(back.size() == 1 && back[0].model == r.model && back[0].params.size() == r.params.size(),
                   "the written file reads back as another camera");
        for (size_t i = 0; i < r.params.size(); ++i)
            FUZZ_CHECK(std::abs(back[0].params[i] - r.params[i]) <= 1e-9 * std::max(1.0, std::abs(r.params[i])),
                       "a parameter changed through write and read");
    }
    if (!f->readRig)
        return 0;
    std::vector<cv::omni::io::RigRecord> rig;
    try {
        rig = f->readRig(text, path);
    } catch (const cv::Exception&) {
        return 0;
    }
    FUZZ_CHECK(rig.size() == cams.size(), "the rig reader and the camera reader disagree on the cameras");
    bool writable = true;
    for (const cv::omni::io::RigRecord& r : rig) {
        for (int i = 0; i < 9; ++i)
            FUZZ_CHECK(std::isfinite(r.R_cr.val[i]), "a non-finite rotation was read");
        for (int i = 0; i < 3; ++i)
            FUZZ_CHECK(std::isfinite(r.t_cr[i]), "a non-finite translation was read");
        FUZZ_CHECK(cv::norm(r.R_cr.t() * r.R_cr - cv::Matx33d::eye(), cv::NORM_INF) < 1e-6 * (rig.size() + 1),
                   "a rotation that is not one was read");
        writable = writable && (r.extrinsicKnown || f->name == "cvomni") &&
                   !(r.lens.model == "mei" && f->name == "kalibr" && std::abs(r.lens.params[3]) > 0);
    }
    if (!writable)
        return 0;
    std::string again;
    try {
        again = f->writeRig(rig);
    } catch (const cv::Exception&) {
        FUZZ_CHECK(f->name == "cvomni", "a rig the format read could not be written");
        return 0;
    }
    try {
        FUZZ_CHECK(f->readRig(again, path).size() == rig.size(), "the written rig reads back with other cameras");
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        FUZZ_CHECK(false, "a written rig did not read back");
    }
    return 0;
}
