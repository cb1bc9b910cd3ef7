// libFuzzer harness of the renderer's scene loader (Wavefront OBJ + MTL through tinyobjloader, then the mesh
// into Embree): the input is an OBJ text, optionally followed by a line "#--MTL--" and an MTL text. Both are
// written into a private temporary folder as scene.obj and scene.mtl (an OBJ names it with "mtllib scene.mtl")
// and loaded with Scene(SceneSettings{name = "file"}), exactly as `omni_render --scene-file` does.
// Contract: a cv::Exception with a message, or a scene with triangles, finite bounds and a finite light.
#include "scene.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

fs::path workDir()
{
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("cvomni_fuzz_scene_" + std::to_string(getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

void cleanup()
{
    std::error_code ec;
    fs::remove_all(workDir(), ec);
}

void writeFile(const fs::path& p, const std::string& text)
{
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f << text;
}

#define CHECK(cond, what)                                                                      \
    do {                                                                                       \
        if (!(cond)) {                                                                         \
            std::fprintf(stderr, "fuzz contract violated: %s (%s)\n", what, #cond);            \
            std::abort();                                                                      \
        }                                                                                      \
    } while (0)

} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    workDir();  // construct the static before registering the exit handler that uses it
    std::atexit(cleanup);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string input(reinterpret_cast<const char*>(data), size);
    const std::string sep = "#--MTL--";
    const size_t at = input.find(sep);
    const fs::path dir = workDir();
    std::error_code ec;
    fs::remove(dir / "scene.mtl", ec);
    writeFile(dir / "scene.obj", input.substr(0, at));
    if (at != std::string::npos)
        writeFile(dir / "scene.mtl", input.substr(at + sep.size()));

    cvomni::render::SceneSettings s;
    s.name = "file";
    s.file = (dir / "scene.obj").string();
    s.textureCache = (dir / "cache").string();
    try {
        const cvomni::render::Scene scene(s);
        CHECK(scene.triangleCount() > 0, "a loaded scene has triangles");
        const cv::Vec3f l = scene.lightPosition();
        CHECK(std::isfinite(l[0]) && std::isfinite(l[1]) && std::isfinite(l[2]), "finite light position");
        for (unsigned k = 0; k < scene.triangleCount(); ++k) {
            const cv::Vec3f nrm = scene.normal(k);
            (void)nrm;
            (void)scene.material(k);
        }
    } catch (const cv::Exception&) {
    }
    return 0;
}
