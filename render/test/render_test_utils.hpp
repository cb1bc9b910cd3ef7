// Helpers of the renderer's tests: run omni_render, read what it wrote, and the lens formulas written
// again here (theta = a r / (1 + b r^2) and its inverse), independently of the renderer's code.
#ifndef CVOMNI_RENDER_TEST_UTILS_HPP
#define CVOMNI_RENDER_TEST_UTILS_HPP

#include "output.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace rt {

namespace fs = std::filesystem;

/** A fresh folder for one test, unique to this process (ctest runs tests in parallel), removed at exit
unless CVOMNI_KEEP_TEST_OUTPUT is set. */
inline fs::path tempDir(const std::string& name)
{
    static std::vector<fs::path> created;
    static const bool registered = [] {
        std::atexit([] {
            if (!std::getenv("CVOMNI_KEEP_TEST_OUTPUT"))
                for (const auto& p : created) {
                    std::error_code ec;
                    fs::remove_all(p, ec);
                }
        });
        return true;
    }();
    (void)registered;
    const fs::path p = fs::temp_directory_path() /
                       ("cvomni_render_test_" + name + "_" + std::to_string(static_cast<long>(getpid())));
    fs::remove_all(p);
    fs::create_directories(p);
    created.push_back(p);
    return p;
}

inline std::string textureCache() { return (fs::temp_directory_path() / "cvomni_render_test_textures").string(); }

struct RunResult {
    int code;
    std::string err;
};

/** Runs omni_render with the arguments (quiet, the tests' texture cache); returns its exit code and stderr. */
inline RunResult runRender(const std::string& args, const std::string& tag)
{
    const fs::path errFile = tempDir("stderr_" + tag) / "stderr.txt";
    const std::string cmd = std::string(CVOMNI_RENDER_EXE) + " --quiet --texture-cache " + textureCache() + " " +
                            args + " > /dev/null 2> " + errFile.string();
    const int status = std::system(cmd.c_str());
    std::ifstream f(errFile);
    std::stringstream ss;
    ss << f.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

inline nlohmann::json readJson(const fs::path& p)
{
    std::ifstream f(p);
    nlohmann::json j;
    f >> j;
    return j;
}

struct Corr {
    cv::Point2d p1, p2;
    cv::Vec3d X;
};

inline std::vector<Corr> readCorrespondences(const fs::path& p)
{
    std::ifstream f(p);
    std::vector<Corr> out;
    Corr c;
    while (f >> c.p1.x >> c.p1.y >> c.p2.x >> c.p2.y >> c.X[0] >> c.X[1] >> c.X[2])
        out.push_back(c);
    return out;
}

/** The camera of ground_truth.json and the lens formulas, written here again for the tests. */
struct Lens {
    std::string model;
    double a = 0, b = 0, scale = 1000, radius = 0, fov = 0, focal = 0, vfov = 0;
    cv::Point2d c;
    int width = 0, height = 0;

    explicit Lens(const nlohmann::json& j)
    {
        model = j["model"];
        width = j["width"];
        height = j["height"];
        fov = j["fov_deg"];
        c = cv::Point2d(j["center"][0], j["center"][1]);
        if (model == "division" || model == "equidistant") {
            a = j["a"];
            b = j["b"];
            scale = j["scale"];
            radius = j["radius"];
        } else if (model == "pinhole") {
            focal = j["focal"];
        } else {
            vfov = j["vertical_fov_deg"];
        }
    }
    bool fisheye() const { return model == "division" || model == "equidistant"; }

    /** Pixel of a camera-frame direction. Division model: theta = a r / (1 + b r^2) solved for r. */
    cv::Point2d project(const cv::Vec3d& X) const
    {
        if (model == "pinhole")
            return cv::Point2d(c.x + focal * X[0] / X[2], c.y + focal * X[1] / X[2]);
        if (model == "equirect") { // longitude atan2(x, z), latitude asin(y / |X|), linear in u and v
            const double lon = std::atan2(X[0], X[2]), lat = std::asin(X[1] / cv::norm(X));
            return cv::Point2d((lon / (fov * CV_PI / 180) + 0.5) * width, (lat / (vfov * CV_PI / 180) + 0.5) * height);
        }
        const double rho = std::hypot(X[0], X[1]);
        const double theta = std::atan2(rho, X[2]);
        // b r^2 theta - a r + theta = 0  ->  r = 2 theta / (a + sqrt(a^2 - 4 b theta^2)) (model units).
        const double r = scale * 2 * theta / (a + std::sqrt(a * a - 4 * b * theta * theta));
        if (rho == 0)
            return c;
        return cv::Point2d(c.x + r * X[0] / rho, c.y + r * X[1] / rho);
    }

    /** Camera-frame unit ray of a pixel. */
    cv::Vec3d ray(const cv::Point2d& p) const
    {
        const cv::Point2d d = p - c;
        if (!fisheye()) {
            cv::Vec3d v(d.x / focal, d.y / focal, 1);
            return v / cv::norm(v);
        }
        const double rpx = std::hypot(d.x, d.y), r = rpx / scale;
        const double theta = a * r / (1 + b * r * r);
        if (rpx == 0)
            return cv::Vec3d(0, 0, 1);
        return cv::Vec3d(std::sin(theta) * d.x / rpx, std::sin(theta) * d.y / rpx, std::cos(theta));
    }

    bool inside(const cv::Point2d& p) const
    {
        if (!(p.x >= 0 && p.y >= 0 && p.x <= width && p.y <= height))
            return false;
        return !fisheye() || std::hypot(p.x - c.x, p.y - c.y) <= radius;
    }
};

struct Frame {
    cv::Matx33d R;
    cv::Vec3d t;
    cv::Vec3d toCam(const cv::Vec3d& X) const { return R * X + t; }
    cv::Vec3d center() const { return -(R.t() * t); }
};

inline std::vector<Frame> readFrames(const nlohmann::json& gt)
{
    std::vector<Frame> out;
    for (const auto& f : gt["frames"]) {
        Frame fr;
        for (int i = 0; i < 3; ++i) {
            fr.t[i] = f["t_cw"][i];
            for (int k = 0; k < 3; ++k)
                fr.R(i, k) = f["R_cw"][i][k];
        }
        out.push_back(fr);
    }
    return out;
}

/** Bilinear sample of a float image at a pixel position (pixel centres at +0.5). */
inline cv::Vec3f bilinear(const cv::Mat& img, const cv::Point2d& p)
{
    const double x = p.x - 0.5, y = p.y - 0.5;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    cv::Vec3f out(0, 0, 0);
    const int nc = img.channels();
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
            const int xx = std::min(std::max(x0 + dx, 0), img.cols - 1), yy = std::min(std::max(y0 + dy, 0), img.rows - 1);
            const float w = float((dx ? fx : 1 - fx) * (dy ? fy : 1 - fy));
            const float* px = img.ptr<float>(yy) + xx * nc;
            for (int k = 0; k < 3; ++k)
                out[k] += w * px[std::min(k, nc - 1)];
        }
    return out;
}

inline double ncc(const std::vector<double>& a, const std::vector<double>& b)
{
    double ma = 0, mb = 0;
    for (size_t i = 0; i < a.size(); ++i) { ma += a[i]; mb += b[i]; }
    ma /= a.size();
    mb /= b.size();
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

inline double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

} // namespace rt

#endif
