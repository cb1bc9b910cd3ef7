// omni_render refuses bad input with a clear message and a non-zero exit code, and writes nothing partial.
#include "render_test_utils.hpp"

#include <fstream>

using namespace rt;

namespace {

void expectRefused(const std::string& args, const std::string& message, const std::string& tag)
{
    const fs::path dir = tempDir("cli_" + tag);
    const RunResult r = runRender("--frames 2 --width 32 --height 32 --spp 1 --out " + (dir / "out").string() + " " +
                                  args, "cli_" + tag);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << "\nstderr: " << r.err;
    EXPECT_FALSE(fs::exists(dir / "out" / "ground_truth.json")) << args;
}

} // namespace

TEST(RenderCli, RefusesNonsensicalCameraParameters)
{
    expectRefused("--fov 0", "fov must be in (0, 360]", "fov0");
    expectRefused("--fov -10", "fov must be in (0, 360]", "fovneg");
    expectRefused("--fov 400", "fov must be in (0, 360]", "fov400");
    expectRefused("--fov 360", "below 360", "fov360");
    expectRefused("--width 0", "must be positive", "width0");
    expectRefused("--height -5", "must be positive", "height");
    expectRefused("--spp 0", "--spp must be at least 1", "spp0");
    expectRefused("--radius -3", "--radius must be at least 1 pixel (got -3)", "radius");
    // theta(r) = a r / (1 + b r^2) stops increasing at r = 1/sqrt(b): here 1/sqrt(50) = 0.14 < R = 0.015 * ...
    expectRefused("--radius 15 --b 5000", "non-monotonic", "bmono");
    expectRefused("--model equidistant --b 0.1", "equidistant model has b = 0", "equib");
    expectRefused("--model pinhole --fov 190", "pinhole camera needs fov < 180", "pinfov");
    expectRefused("--model equirect --fov 360", "exceeds 180", "equirect");
    expectRefused("--model fisheye", "model", "model");
}

TEST(RenderCli, RefusesBadMotionsAndScenes)
{
    expectRefused("--frames 0", "--frames must be at least 1", "frames0");
    expectRefused("--motion spiral", "motion", "motion");
    expectRefused("--axis sideways", "--axis must be", "axis");
    expectRefused("--axis 0,0,0", "non-zero", "axis0");
    expectRefused("--motion forward --frames 200 --step 0.1", "outside the room", "leaves");
    expectRefused("--turntable-radius -1", "--turntable-radius must be >= 0", "ttr");
    expectRefused("--match-noise -1", "--match-noise must be >= 0", "noise");
    expectRefused("--outliers 1.5", "--outliers must be a fraction", "outliers");
    expectRefused("--marker 1,2", "--marker must be", "marker");
    expectRefused("--scene empty", "needs at least one --marker", "empty");
}

TEST(RenderCli, RefusesMissingFilesAndUnwritableFolders)
{
    expectRefused("--texture-dir /nonexistent/textures", "texture folder /nonexistent/textures does not exist", "texdir");
    const fs::path emptyDir = tempDir("cli_empty_textures");
    expectRefused("--texture-dir " + emptyDir.string(), "holds no image files", "texempty");
    expectRefused("--scene-file /nonexistent/scene.obj", "scene file /nonexistent/scene.obj does not exist", "obj");

    // An OBJ whose material names a texture that is not there.
    const fs::path obj = tempDir("cli_obj_missing_texture");
    std::ofstream(obj / "s.mtl") << "newmtl m\nmap_Kd missing.png\n";
    std::ofstream(obj / "s.obj") << "mtllib s.mtl\nv 0 0 1\nv 1 0 1\nv 0 1 1\nusemtl m\nf 1 2 3\n";
    expectRefused("--scene-file " + (obj / "s.obj").string(), "names a missing texture", "objtex");

    // Output folder: a path through a regular file, and one under /proc.
    const fs::path d = tempDir("cli_unwritable");
    std::ofstream(d / "file") << "x";
    RunResult r = runRender("--frames 1 --width 16 --height 16 --out " + (d / "file" / "out").string(), "cli_unwritable");
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find("output folder"), std::string::npos) << r.err;
    r = runRender("--frames 1 --width 16 --height 16 --out /proc/cvomni_render_out", "cli_proc");
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find("output folder"), std::string::npos) << r.err;
}

TEST(RenderCli, HelpExplainsTheFlags)
{
    const fs::path help = tempDir("help") / "help.txt";
    const std::string cmd = std::string(CVOMNI_RENDER_EXE) + " --help > " + help.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    std::ifstream f(help);
    std::stringstream ss;
    ss << f.rdbuf();
    for (const char* flag : {"--scene", "--motion", "--frames", "--step", "--width", "--height", "--model", "--fov",
                             "--radius", "--b", "--spp", "--seed", "--out", "--all-pairs", "--match-noise", "--outliers",
                             "--axis", "--turntable-radius", "--scene-file", "--texture-dir", "--threads"})
        EXPECT_NE(ss.str().find(flag), std::string::npos) << flag;
}

TEST(RenderCli, OutputHasNoTemporaryFiles)
{
    const fs::path dir = tempDir("cli_complete");
    ASSERT_EQ(runRender("--frames 2 --width 32 --height 32 --spp 1 --out " + dir.string(), "cli_complete").code, 0);
    int files = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file())
            continue;
        ++files;
        EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
    }
    EXPECT_EQ(files, 2 + 2 + 1 + 1); // images, depth, one pair, ground_truth.json
}

TEST(RenderCli, ARerunIntoTheSameFolderLeavesOneSequence)
{
    const fs::path dir = tempDir("cli_rerun");
    ASSERT_EQ(runRender("--frames 3 --width 24 --height 24 --spp 1 --all-pairs --out " + dir.string(), "cli_rerun").code, 0);
    ASSERT_TRUE(fs::exists(dir / "images/000002.png"));
    // Files the renderer does not write are the user's: a rerun leaves them, however close their names.
    const char* others[] = {"images/0000020.png", "images/000002.jpeg", "images/notes.png", "depth/00000a.exr",
                            "correspondences/000000_00002.txt", "correspondences/000000-000002.txt",
                            "images/.000002.tmp_1.png", "images/000002.tmp1_1.png"};
    for (const char* f : others)
        std::ofstream(dir / f) << "mine";
    ASSERT_EQ(runRender("--frames 2 --width 24 --height 24 --spp 1 --out " + dir.string(), "cli_rerun2").code, 0);
    for (const char* f : others)
        EXPECT_TRUE(fs::exists(dir / f)) << f;
    EXPECT_FALSE(fs::exists(dir / "images/000002.png"));
    EXPECT_FALSE(fs::exists(dir / "depth/000002.exr"));
    EXPECT_FALSE(fs::exists(dir / "correspondences/000000_000002.txt"));
    EXPECT_TRUE(fs::exists(dir / "correspondences/000000_000001.txt"));
    EXPECT_EQ(readJson(dir / "ground_truth.json")["frames"].size(), 2u);
}
