// Scene "room-photo": the room of buildRoom textured with photographs (render/textures/, CC0 or public domain),
// with blank painted walls, a brick wall, a gravel floor, and a window onto a sky brighter than white.
#include "scene.hpp"

#include <cstdlib>
#include <filesystem>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

std::string roomPhotoTextureDir()
{
    if (const char* env = std::getenv("CVOMNI_ROOM_PHOTO_TEXTURES"); env && *env)
        return env;
#ifdef CVOMNI_ROOM_PHOTO_TEXTURES
    const std::string source = CVOMNI_ROOM_PHOTO_TEXTURES;
#else
    const std::string source = "render/textures";
#endif
    // The source tree it was built from, else where `pip install .` puts them: <prefix>/share/cvomni/textures
    // beside <prefix>/bin/omni_render.
    std::error_code ec;
    if (fs::is_directory(fs::path(source) / "sky", ec))
        return source;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const fs::path installed = exe.parent_path().parent_path() / "share" / "cvomni" / "textures";
        if (fs::is_directory(installed / "sky", ec))
            return installed.string();
    }
    return source;
}

namespace {

int textureNamed(const TextureLibrary& lib, const std::string& stem)
{
    for (int i = 0; i < lib.size(); ++i)
        if (fs::path(lib.file(i)).stem().string() == stem)
            return i;
    return -1;
}

} // namespace

void Scene::buildRoomPhoto(const SceneSettings& s)
{
    const std::string builtin = roomPhotoTextureDir();
    std::error_code ec;
    if (!fs::is_directory(fs::path(builtin) / "sky", ec))
        CV_Error(cv::Error::StsBadArg, "scene room-photo: its texture folder " + builtin +
                                           " (with sky/) does not exist; set CVOMNI_ROOM_PHOTO_TEXTURES to "
                                           "the source tree's render/textures");
    SceneSettings room = s;
    if (room.textureDir.empty())
        room.textureDir = builtin;
    CV_Assert(materials_.empty());
    buildRoom(room);
    // buildRoom's first six materials are the room's surfaces: walls z = -Z, x = +X, z = +Z, x = -X, the floor,
    // the ceiling. Two walls and the ceiling become blank paint; the others keep a photograph.
    CV_Assert(materials_.size() >= 6);
    const int brick = textureNamed(textures_, "brick"), gravel = textureNamed(textures_, "gravel");
    if (brick >= 0)
        materials_[0] = Material{brick, cv::Vec3f(1, 1, 1), false};
    materials_[1] = Material{-1, cv::Vec3f(0.86f, 0.84f, 0.79f), false};
    materials_[3] = Material{-1, cv::Vec3f(0.80f, 0.82f, 0.84f), false};
    if (gravel >= 0)
        materials_[4] = Material{gravel, cv::Vec3f(1, 1, 1), false};
    materials_[5] = Material{-1, cv::Vec3f(0.93f, 0.93f, 0.91f), false};

    // The window: 1 cm in front of the wall x = -3, 2.4 m wide (z in [-1.2, 1.2]) and 1.6 m tall (y in
    // [-0.9, 0.7]), the photograph of a sky once across it, emissive at 6 times the photograph (HDR: most of it
    // is brighter than white, so it clips and its glare spreads around it).
    const int sky = textures_.add((fs::path(builtin) / "sky" / "rocket.jpg").string());
    const int m = addMaterial(Material{sky, cv::Vec3f(6.0f, 6.0f, 6.0f), true});
    const float x = -3.0f + 0.01f, z0 = -1.2f, z1 = 1.2f, top = -0.9f, bottom = 0.7f;
    const cv::Vec3f p0(x, top, z0), p1(x, top, z1), p2(x, bottom, z1), p3(x, bottom, z0);
    addTriangle(p0, p1, p2, {0, 0}, {1, 0}, {1, 1}, m);
    addTriangle(p0, p2, p3, {0, 0}, {1, 1}, {0, 1}, m);
}

} // namespace render
} // namespace cvomni
