// omni_render against hostile input and a shared output folder: the OBJ/MTL loader keeps to the OBJ's folder and
// refuses huge faces, bad indices and non-finite values; textures are checked before they are decoded; the output
// folder is locked; strict numbers on the command line; outputs never replace a non-regular file.
#include "render_test_utils.hpp"

#include "folder_lock.hpp"
#include "scene.hpp"
#include "sequence.hpp"

#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <fstream>

#include <sys/stat.h>

using namespace rt;
using cvomni::render::Scene;
using cvomni::render::SceneSettings;

namespace {

const char* kTriangle = "v 0 0 1\nv 1 0 1\nv 0 1 1\nvt 0 0\nvt 1 0\nvt 0 1\n";

std::string loadError(const fs::path& obj, bool allowOutside = false, uint64_t maxPixels = uint64_t(1) << 28)
{
    SceneSettings s;
    s.name = "file";
    s.file = obj.string();
    s.allowOutsidePaths = allowOutside;
    s.maxImagePixels = maxPixels;
    try {
        Scene scene(s);
    } catch (const cv::Exception& e) {
        return e.err;
    }
    return "";
}

void writeTexture(const fs::path& p, int size = 8)
{
    cv::Mat m(size, size, CV_8UC3, cv::Scalar(10, 200, 30));
    ASSERT_TRUE(cv::imwrite(p.string(), m));
}

/** A PNG of 1 x 1 pixel whose header claims w x h (the bytes after IHDR are those of the small image). */
void writeLyingPng(const fs::path& p, uint32_t w, uint32_t h)
{
    std::vector<unsigned char> b;
    ASSERT_TRUE(cv::imencode(".png", cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3)), b));
    for (int k = 0; k < 4; ++k) {
        b[16 + k] = (w >> (24 - 8 * k)) & 255;
        b[20 + k] = (h >> (24 - 8 * k)) & 255;
    }
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), long(b.size()));
}

} // namespace

TEST(RenderSecurity, MtllibOutsideTheObjFolderIsRefused)
{
    const fs::path d = tempDir("sec_mtl_outside");
    fs::create_directories(d / "scene");
    std::ofstream(d / "outside.mtl") << "newmtl m\nKd 1 0 0\n";
    std::ofstream(d / "scene" / "a.obj") << "mtllib ../../../../../etc/passwd\n" << kTriangle << "f 1 2 3\n";
    std::string err = loadError(d / "scene" / "a.obj");
    EXPECT_NE(err.find("outside the OBJ's folder"), std::string::npos) << err;
    EXPECT_NE(err.find("--allow-outside-paths"), std::string::npos) << err;
    std::ofstream(d / "scene" / "b.obj") << "mtllib ../outside.mtl\n" << kTriangle << "usemtl m\nf 1 2 3\n";
    err = loadError(d / "scene" / "b.obj");
    EXPECT_NE(err.find("'../outside.mtl' is outside"), std::string::npos) << err;
    EXPECT_EQ(loadError(d / "scene" / "b.obj", true), "");  // allowed on request
    std::ofstream(d / "scene" / "c.obj") << "mtllib " << (d / "outside.mtl").string() << "\n" << kTriangle
                                         << "f 1 2 3\n";
    err = loadError(d / "scene" / "c.obj");
    EXPECT_NE(err.find("outside the OBJ's folder"), std::string::npos) << err;
    // A symbolic link inside the folder to a file outside it is outside too.
    fs::create_symlink(d / "outside.mtl", d / "scene" / "link.mtl");
    std::ofstream(d / "scene" / "e.obj") << "mtllib link.mtl\n" << kTriangle << "f 1 2 3\n";
    EXPECT_NE(loadError(d / "scene" / "e.obj").find("outside"), std::string::npos);
}

TEST(RenderSecurity, AnAbsolutePathInsideTheFolderWorks)
{
    const fs::path d = tempDir("sec_mtl_absolute");
    writeTexture(d / "t.png");
    std::ofstream(d / "s.mtl") << "newmtl m\nmap_Kd " << (d / "t.png").string() << "\n";
    std::ofstream(d / "s.obj") << "mtllib " << (d / "s.mtl").string() << "\n" << kTriangle << "usemtl m\nf 1/1 2/2 3/3\n";
    EXPECT_EQ(loadError(d / "s.obj"), "");
    // The same MTL with a texture outside the folder.
    fs::create_directories(d / "sub");
    std::ofstream(d / "sub" / "s.mtl") << "newmtl m\nmap_Kd ../t.png\n";
    std::ofstream(d / "sub" / "s.obj") << "mtllib s.mtl\n" << kTriangle << "usemtl m\nf 1/1 2/2 3/3\n";
    const std::string err = loadError(d / "sub" / "s.obj");
    EXPECT_NE(err.find("texture (map_Kd) of material 'm'"), std::string::npos) << err;
    EXPECT_NE(err.find("outside"), std::string::npos) << err;
    EXPECT_EQ(loadError(d / "sub" / "s.obj", true), "");
}

namespace {

/** An OBJ of n vertices on a circle and `faces` faces, each the polygon through all of them. */
void writePolygonObj(const fs::path& path, int n, int faces)
{
    std::ofstream f(path);
    for (int i = 0; i < n; ++i)
        f << "v " << std::cos(2 * CV_PI * i / n) << " " << std::sin(2 * CV_PI * i / n) << " 2\n";
    for (int k = 0; k < faces; ++k) {
        f << "f";
        for (int i = 1; i <= n; ++i)
            f << " " << i;
        f << "\n";
    }
}

/** loadError of path, and the seconds it took. */
std::string timedLoadError(const fs::path& path, double& secs)
{
    const auto t0 = std::chrono::steady_clock::now();
    const std::string err = loadError(path);
    secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return err;
}

} // namespace

TEST(RenderSecurity, AHugeFaceIsRefusedQuickly)
{
    const fs::path d = tempDir("sec_huge_face");
    double secs = 0;
    writePolygonObj(d / "big.obj", 200000, 1);
    const std::string err = timedLoadError(d / "big.obj", secs);
    EXPECT_NE(err.find("a face with more than 10000 vertices"), std::string::npos) << err;
    EXPECT_LT(secs, 5.0);
    // A polygon at the limit is triangulated (a control: the limit is not 0).
    writePolygonObj(d / "ok.obj", 2000, 1);
    EXPECT_EQ(loadError(d / "ok.obj"), "");
    // Many faces, each under the limit, whose triangulation together would take minutes: refused before it.
    writePolygonObj(d / "many.obj", 9000, 12);
    const std::string many = timedLoadError(d / "many.obj", secs);
    EXPECT_LT(secs, 5.0);
    EXPECT_NE(many.find("line 9012: the faces of more than 32 vertices hold more than 100000 vertices together"),
              std::string::npos) << many;
}

TEST(RenderSecurity, BadIndicesAndNonFiniteValuesAreRefused)
{
    const fs::path d = tempDir("sec_indices");
    const std::pair<std::string, std::string> cases[] = {
        {"f 1 2 100000000000000000000\n", "'100000000000000000000' is not an index"},
        {"f 1 2 1e20\n", "'1e20' is not an index"},
        {"f 1 2 4\n", "names vertex 4, but 3 are defined"},
        {"f 1 2 -4\n", "names vertex -4, but 3 are defined"},
        {"f 1 2 0\n", "names vertex 0"},
        {"f 1/1 2/2 3/9\n", "names texture coordinate 9"},
        {"f 1 2 3.5\n", "not an index"},
        {"f 1 2\n", "at least 3 vertices"},
        {"v nan 0 0\nf 1 2 4\n", "'nan' is not a finite number"},
        {"v 1e39 0 0\nf 1 2 4\n", "'1e39' is not a finite number"},
        {"v inf 0 0\nf 1 2 4\n", "'inf' is not a finite number"},
        {"vt nan 0\nf 1/4 2/1 3/1\n", "'nan' is not a finite number"},
    };
    int k = 0;
    for (const auto& c : cases) {
        const fs::path obj = d / ("case" + std::to_string(k++) + ".obj");
        std::ofstream(obj) << kTriangle << c.first;
        const std::string err = loadError(obj);
        EXPECT_NE(err.find(c.second), std::string::npos) << c.first << "-> " << err;
        EXPECT_NE(err.find("line"), std::string::npos) << err;
    }
    std::ofstream(d / "good.obj") << kTriangle << "f -3/-3 -2/-2 -1/-1\n";  // relative indices: a control
    EXPECT_EQ(loadError(d / "good.obj"), "");
}

TEST(RenderSecurity, OversizedTexturesAreRefusedBeforeDecoding)
{
    const fs::path d = tempDir("sec_big_texture");
    writeLyingPng(d / "big.png", 100000, 100000);
    std::ofstream(d / "s.mtl") << "newmtl m\nmap_Kd big.png\n";
    std::ofstream(d / "s.obj") << "mtllib s.mtl\n" << kTriangle << "usemtl m\nf 1/1 2/2 3/3\n";
    const std::string err = loadError(d / "s.obj");
    EXPECT_NE(err.find("big.png' claims 100000 x 100000 pixels"), std::string::npos) << err;
    EXPECT_NE(err.find("--max-image-pixels"), std::string::npos) << err;
    // The same through --texture-dir, and the flag that lowers the limit below a real texture.
    fs::create_directories(d / "tex");
    writeLyingPng(d / "tex" / "big.png", 100000, 100000);
    const fs::path out = d / "out";
    RunResult r = runRender("--frames 1 --width 32 --spp 1 --texture-dir " + (d / "tex").string() + " --out " +
                                out.string(), "sec_big_texture");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("claims 100000 x 100000 pixels"), std::string::npos) << r.err;
    fs::create_directories(d / "tex2");
    writeTexture(d / "tex2" / "t.png", 64);
    r = runRender("--frames 1 --width 32 --spp 1 --max-image-pixels 4000 --texture-dir " + (d / "tex2").string() +
                      " --out " + out.string(), "sec_small_limit");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("claims 64 x 64 pixels"), std::string::npos) << r.err;
    r = runRender("--frames 1 --width 32 --spp 1 --max-image-pixels 4096 --texture-dir " + (d / "tex2").string() +
                      " --out " + out.string(), "sec_limit_ok");
    EXPECT_EQ(r.code, 0) << r.err;
}

TEST(RenderSecurity, TruncatedTexturesAreErrors)
{
    const fs::path d = tempDir("sec_truncated_texture");
    for (const std::string ext : {".png", ".jpg"}) {
        cv::Mat m(64, 64, CV_8UC3);
        cv::randu(m, 0, 255);
        std::vector<unsigned char> b;
        ASSERT_TRUE(cv::imencode(ext, m, b));
        fs::create_directories(d / ext.substr(1));
        std::ofstream(d / ext.substr(1) / ("t" + ext), std::ios::binary)
            .write(reinterpret_cast<const char*>(b.data()), long(b.size() / 2));
        const RunResult r = runRender("--frames 1 --width 32 --spp 1 --texture-dir " + (d / ext.substr(1)).string() +
                                          " --out " + (d / "out").string(), "sec_trunc" + ext.substr(1));
        EXPECT_EQ(r.code, 2) << ext;
        EXPECT_NE(r.err.find("t" + ext + "': a "), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("cut short"), std::string::npos) << r.err;
    }
}

TEST(RenderSecurity, ASecondWriterOfAnOutputFolderIsRefused)
{
    const fs::path out = tempDir("sec_lock") / "out";
    fs::create_directories(out);
    {
        const cvomni::tools::FolderLock held(out.string(), "omni_render");  // a run under way
        cvomni::render::RenderSettings s;
        s.out = out.string();
        s.width = s.height = 32;
        s.spp = 1;
        s.motion.frames = 1;
        s.quiet = true;
        s.scene.textureCache = textureCache();
        try {
            cvomni::render::renderSequence(s);
            FAIL() << "a locked folder was written";
        } catch (const cv::Exception& e) {
            EXPECT_NE(e.err.find(" is being written by omni_render (pid " + std::to_string(getpid())), std::string::npos)
                << e.err;
        }
        EXPECT_FALSE(fs::exists(out / "images" / "000000.png"));
        // The command line says the same.
        const RunResult r = runRender("--frames 1 --width 32 --spp 1 --out " + out.string(), "sec_lock_cli");
        EXPECT_EQ(r.code, 2);
        EXPECT_NE(r.err.find("is being written by omni_render"), std::string::npos) << r.err;
    }
    // Released: the folder can be written, and the lock is gone afterwards.
    const RunResult r = runRender("--frames 1 --width 32 --spp 1 --out " + out.string(), "sec_lock_after");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(out / "ground_truth.json"));
    EXPECT_FALSE(fs::exists(out / ".cvomni.lock"));
}

TEST(RenderSecurity, OutputsNeverReplaceANonRegularFile)
{
    const fs::path out = tempDir("sec_fifo") / "out";
    fs::create_directories(out / "images");
    ASSERT_EQ(::mkfifo((out / "ground_truth.json").c_str(), 0644), 0);
    RunResult r = runRender("--frames 1 --width 32 --spp 1 --out " + out.string(), "sec_fifo");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("ground_truth.json' exists and is a FIFO"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_fifo(out / "ground_truth.json"));
    EXPECT_FALSE(fs::exists(out / "images" / "000000.png"));  // refused before anything is written
    fs::remove(out / "ground_truth.json");
    // A frame's name taken by a FIFO, and by a symbolic link to the null device.
    ASSERT_EQ(::mkfifo((out / "images" / "000000.png").c_str(), 0644), 0);
    r = runRender("--frames 1 --width 32 --spp 1 --out " + out.string(), "sec_fifo2");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("000000.png' exists and is a FIFO"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_fifo(out / "images" / "000000.png"));
    fs::remove(out / "images" / "000000.png");
    fs::create_directories(out / "depth");
    fs::create_symlink("/dev/null", out / "depth" / "000000.exr");
    r = runRender("--frames 1 --width 32 --spp 1 --out " + out.string(), "sec_devnull");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("000000.exr' exists and is a character device"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_symlink(out / "depth" / "000000.exr"));
    EXPECT_TRUE(fs::is_character_file("/dev/null"));
    EXPECT_FALSE(fs::exists(out / "ground_truth.json"));
    fs::remove(out / "depth" / "000000.exr");
    r = runRender("--frames 1 --width 32 --spp 1 --out " + out.string(), "sec_fifo_ok");  // a control
    EXPECT_EQ(r.code, 0) << r.err;
}

TEST(RenderSecurity, StrictNumbersOnTheCommandLine)
{
    const fs::path out = tempDir("sec_cli") / "out";
    const std::pair<std::string, std::string> cases[] = {
        {"--center 1,2,3", "--center must be CX,CY"},
        {"--center 20", "--center must be CX,CY"},
        {"--center nan,nan", "--center must be CX,CY"},
        {"--motion side --start 0.1,0.2", "--start must be X,Y,Z"},
        {"--turntable-center 1,2", "--turntable-center must be X,Y,Z"},
        {"--marker 1,2,3,4,5", "--marker must be"},
        {"--radius nan", "--radius: 'nan' is not a number"},
        {"--radius 1e-320", "--radius must be at least 1 pixel (got 9.99989e-321)"},
        {"--radius 0.5", "--radius must be at least 1 pixel (got 0.5)"},
        {"--step nan", "--step: 'nan' is not a number"},
        {"--fov inf", "--fov: 'inf' is not a finite number"},
        {"--b nan", "--b: 'nan'"},
        {"--seed -1", "--seed: must be an integer"},
        {"--match-noise 1e6", "--match-noise 1e+06 px is more than 5 % of the image's short side"},
        {"--out ''", "--out must name a folder"},
    };
    for (const auto& c : cases) {
        const RunResult r = runRender("--frames 2 --width 32 --spp 1 --out " + out.string() + " " + c.first, "sec_cli");
        EXPECT_NE(r.code, 0) << c.first;
        EXPECT_NE(r.err.find(c.second), std::string::npos) << c.first << "\nstderr: " << r.err;
        EXPECT_FALSE(fs::exists(out / "ground_truth.json")) << c.first;
    }
    // A turntable radius of 1e308 puts the camera outside the room; the message prints it readably.
    const RunResult r = runRender("--frames 2 --width 32 --spp 1 --out " + out.string() + " --turntable-radius 1e308",
                                  "sec_cli_ttr");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("1e+308"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--turntable-radius on a turntable"), std::string::npos) << r.err;
    EXPECT_LT(r.err.size(), 400u) << r.err;
}

TEST(RenderSecurity, TheSceneLoaderFuzzCorpusLoadsOrFailsWithAMessage)
{
    // The fuzz harness's inputs (render/fuzz: an OBJ, optionally "#--MTL--" and an MTL), replayed in every build:
    // each loads into a scene with triangles or is refused with a message, within a second.
    const fs::path work = tempDir("sec_corpus");
    int files = 0, refused = 0;
    for (const char* sub : {"corpus/scene_loader", "regressions/scene_loader"}) {
        const fs::path dir = fs::path(CVOMNI_RENDER_SOURCE_DIR) / "fuzz" / sub;
        if (!fs::is_directory(dir))
            continue;
        for (const auto& e : fs::directory_iterator(dir)) {
            std::ifstream f(e.path(), std::ios::binary);
            const std::string input((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
            const size_t at = input.find("#--MTL--");
            fs::remove(work / "scene.mtl");
            std::ofstream(work / "scene.obj", std::ios::binary) << input.substr(0, at);
            if (at != std::string::npos)
                std::ofstream(work / "scene.mtl", std::ios::binary) << input.substr(at + 8);
            const auto t0 = std::chrono::steady_clock::now();
            const std::string err = loadError(work / "scene.obj");
            EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0) << e.path();
            ++files;
            refused += !err.empty();
        }
    }
    EXPECT_GE(files, 15);
    EXPECT_GT(refused, 0);
    EXPECT_LT(refused, files);  // some load (cube.obj, triangle.obj, large_polygon.obj)
    // The hostile ones among them are refused for the stated reason.
    const std::pair<const char*, const char*> expected[] = {
        {"mtllib_outside.obj", "outside the OBJ's folder"}, {"mtllib_absolute_outside.obj", "outside the OBJ's folder"},
        {"map_kd_outside.obj", "outside the OBJ's folder"}, {"huge_index.obj", "is not an index"},
        {"nonfinite_values.obj", "is not a finite number"}};
    for (const auto& x : expected) {
        std::ifstream f(fs::path(CVOMNI_RENDER_SOURCE_DIR) / "fuzz" / "corpus" / "scene_loader" / x.first);
        const std::string input((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        const size_t at = input.find("#--MTL--");
        fs::remove(work / "scene.mtl");
        std::ofstream(work / "scene.obj") << input.substr(0, at);
        if (at != std::string::npos)
            std::ofstream(work / "scene.mtl") << input.substr(at + 8);
        const std::string err = loadError(work / "scene.obj");
        EXPECT_NE(err.find(x.second), std::string::npos) << x.first << ": " << err;
    }
}
