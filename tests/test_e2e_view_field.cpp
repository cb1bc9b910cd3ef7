// End to end: detectViewField on images rendered by omni_render, against the view field the renderer was given
// (centre within 0.5 px, radius within 0.2 %). The lenses differ in size, position, aspect of the image,
// field of view (up to 220 degrees) and distortion b, and every frame of a short sequence is checked: the scene
// content near the rim (dark corners, the floor, bright ceiling) changes from frame to frame.
#include "opencv2/omni/view_field.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

struct Lens {
    const char* name;
    int width, height;
    double fov, b;
    double cx, cy, radius;  // radius <= 0: the renderer's default (0.48 min(w, h), centred)
    const char* motion;
    double step;  // degrees for the turntable, metres otherwise
};

//! gtest prints a parameter by its name (its bytes otherwise).
void PrintTo(const Lens& lens, std::ostream* os) { *os << lens.name; }

/** Renders a few frames of the room with the given lens into a fresh folder; returns the folder. */
fs::path render(const Lens& lens, int frames)
{
    const fs::path dir = fs::temp_directory_path() /
                         ("cvomni_e2e_vf_" + std::string(lens.name) + "_" + std::to_string(getpid()));
    fs::remove_all(dir);
    std::ostringstream cmd;
    cmd << CVOMNI_RENDER_EXE << " --scene room --motion " << lens.motion << " --frames " << frames
        << " --step " << lens.step << " --width " << lens.width << " --height " << lens.height
        << " --model division --fov "
        << lens.fov << " --b " << lens.b << " --spp 2 --seed 3 --points 10 --quiet --out " << dir.string();
    if (lens.radius > 0)
        cmd << " --radius " << lens.radius << " --center " << lens.cx << "," << lens.cy;
    cmd << " > " << (dir.string() + ".log") << " 2>&1";
    const int rc = std::system(cmd.str().c_str());
    EXPECT_EQ(rc, 0) << "omni_render failed: " << cmd.str();
    return dir;
}

class ViewFieldOnRenders : public ::testing::TestWithParam<Lens> {};

TEST_P(ViewFieldOnRenders, CentreWithinHalfPixelRadiusWithinAFifthPercent)
{
    const Lens lens = GetParam();
    const fs::path dir = render(lens, 3);
    std::ifstream f(dir / "ground_truth.json");
    ASSERT_TRUE(f.good()) << "no ground_truth.json in " << dir;
    const nlohmann::json gt = nlohmann::json::parse(f);
    const cv::Point2d c(gt["camera"]["center"][0].get<double>(), gt["camera"]["center"][1].get<double>());
    const double R = gt["camera"]["radius"].get<double>();
    ASSERT_EQ(gt["frames"].size(), 3u);
    for (const auto& frame : gt["frames"]) {
        const std::string image = (dir / frame["image"].get<std::string>()).string();
        const cv::Mat img = cv::imread(image, cv::IMREAD_COLOR);
        ASSERT_FALSE(img.empty()) << image;
        const cv::omni::ViewField vf = cv::omni::detectViewField(img);
        std::printf("[%s] %s: centre error %.3f px, radius error %.3f %%\n", lens.name,
                    frame["image"].get<std::string>().c_str(), cv::norm(vf.center - c),
                    100 * std::abs(vf.radius - R) / R);
        EXPECT_LT(cv::norm(vf.center - c), 0.5) << lens.name << " " << image << ": centre (" << vf.center.x << ", "
                                                << vf.center.y << ") vs (" << c.x << ", " << c.y << ")";
        EXPECT_LT(std::abs(vf.radius - R) / R, 0.002)
            << lens.name << " " << image << ": radius " << vf.radius << " vs " << R;
        EXPECT_FALSE(vf.elliptic) << lens.name << " " << image << ": a circular field reported as an ellipse";
    }
    fs::remove_all(dir);
    fs::remove(dir.string() + ".log");
}

INSTANTIATE_TEST_SUITE_P(
    Lenses, ViewFieldOnRenders,
    ::testing::Values(Lens{"centred183", 512, 512, 183.0, -1.0, 0, 0, 0, "turntable", 20.0},
                      Lens{"offcentre190", 480, 400, 190.0, 0.0, 251.3, 196.7, 180.0, "turntable", 20.0},
                      Lens{"wide220", 448, 448, 220.0, -2.0, 220.6, 227.2, 200.0, "side", 0.2}),
    [](const ::testing::TestParamInfo<Lens>& info) { return std::string(info.param.name); });

} // namespace
