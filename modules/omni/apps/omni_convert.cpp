// omni_convert: a camera calibration file of one tool to the file of another (opencv2/omni/io.hpp): cvomni's
// calib.json / ground_truth.json, Basalt, Kalibr, OCamCalib, OpenCV omnidir / fisheye, COLMAP, WoodScape. The lens
// is refitted when the target format does not hold its model; the largest angular error of the conversion and the
// angle up to which the target's tool maps rays are printed, so that the loss is known.
#include "opencv2/omni/io.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <string>

namespace {

std::string joined(const std::vector<std::string>& v)
{
    std::string s;
    for (const std::string& x : v)
        s += (s.empty() ? "" : ", ") + x;
    return s;
}

std::string fmt(const char* f, double x)
{
    char buf[64];
    std::snprintf(buf, sizeof(buf), f, x);
    return buf;
}

} // namespace

int main(int argc, char** argv)
{
    std::string in, out, to, from, model;
    int index = 0;
    std::vector<int> size;
    bool quiet = false;
    CLI::App app{"omni_convert: converts a camera calibration file into the file of another tool. Formats: " +
                 joined(cv::omni::cameraFileFormats()) +
                 ". The input format is detected from the content unless --from is given. When the target format "
                 "does not hold the camera's lens model, the lens is refitted over its view field (a least-squares "
                 "fit of the rays) and the largest angle between the rays of the two lenses is printed, with the angle "
                 "up to which the target's tool maps rays (COLMAP, cv::fisheye and Kalibr's pinhole-equi stop before "
                 "90 degrees). Pixel conventions (OpenCV's integer pixel centres, OCamCalib's (row, column) centre) "
                 "are converted. The output is written atomically. Exit code 0 on success, 1 on a bad or unwritable "
                 "file, > 1 on a bad command line."};
    app.add_option("IN", in, "Input calibration file")->required();
    app.add_option("OUT", out, "Output calibration file")->required();
    app.add_option("--to", to, "Output format: " + joined(cv::omni::cameraFileFormats()))
        ->required()
        ->check(CLI::IsMember(cv::omni::cameraFileFormats()));
    app.add_option("--from", from, "Input format (default: detected from the content)")
        ->check(CLI::IsMember(cv::omni::cameraFileFormats()));
    app.add_option("--model", model,
                   "Lens model to write (default: the camera's own when the output format holds it, else the "
                   "format's default; kalibr: mei, eucm, ds, kb; basalt: kb, eucm, ds)");
    app.add_option("--index", index, "Camera of a multi-camera input file (Kalibr cam<index>, ...)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--size", size,
                   "Image width and height in pixels, for an input without them (calib.json files written before "
                   "they were recorded); the other formats need them")
        ->expected(2)
        ->check(CLI::PositiveNumber);
    app.add_flag("--quiet", quiet, "Print nothing on success");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        cv::omni::OmniCamera cam = cv::omni::readCamera(in, from, index);
        if (size.size() == 2) {
            if (cam.width > 0 && (cam.width != size[0] || cam.height != size[1]))
                throw std::runtime_error("--size " + std::to_string(size[0]) + " " + std::to_string(size[1]) +
                                         " differs from the image size of '" + in + "' (" +
                                         std::to_string(cam.width) + " x " + std::to_string(cam.height) + ")");
            cam.width = size[0];
            cam.height = size[1];
        }
        cv::omni::CameraExport r;
        cv::omni::writeCamera(cam, out, to, model, &r);
        if (!quiet)
            std::cout << "wrote " << out << " (" << r.format << ", model " << r.model << ", from " << cam.model
                      << "): max angular error " << fmt("%.4g", r.maxAngularErrorDeg) << " deg, rays held up to "
                      << fmt("%.2f", r.heldAngleDeg) << " deg off axis (view field " << fmt("%.2f", cam.fov / 2)
                      << " deg)\n";
        return 0;
    } catch (const cv::Exception& e) {
        std::cerr << "omni_convert: error: " << e.err << std::endl;
    } catch (const std::exception& e) {
        std::cerr << "omni_convert: error: " << e.what() << std::endl;
    }
    return 1;
}
