// The scenes: one triangle mesh with per-vertex texture coordinates and per-triangle materials, built into
// an Embree 3 BVH. Built-in scenes ("room", "empty"), Wavefront OBJ + MTL files, and small marker spheres.
#ifndef CVOMNI_RENDER_SCENE_HPP
#define CVOMNI_RENDER_SCENE_HPP

#include "textures.hpp"

#include <embree3/rtcore.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

namespace cvomni {
namespace render {

struct Material {
    int texture = -1;                  //!< TextureLibrary id, -1 for a plain colour
    cv::Vec3f color = cv::Vec3f(1, 1, 1); //!< multiplies the texture (or is the colour)
    bool emissive = false;             //!< ignores the lighting (markers)
};

/** An axis-aligned box the cameras must stay out of (an object's bounds). */
struct Obstacle {
    cv::Vec3d lo, hi;
};

struct SceneSettings {
    std::string name = "room";     //!< "room", "room-photo", "empty" or "file"
    std::string file;              //!< OBJ path for name == "file"
    std::string textureDir;        //!< image files to texture the room with instead of generated ones
    std::string textureCache;      //!< folder for generated textures (default: defaultTextureCache())
    uint64_t seed = 0;
    std::vector<cv::Vec4d> markers; //!< (x, y, z, radius) white emissive spheres
    uint64_t maxImagePixels = uint64_t(1) << 28; //!< a texture whose header claims more pixels is refused
    bool allowOutsidePaths = false; //!< the OBJ's mtllib and map_Kd may name files outside the OBJ's folder
    int maxFaceVertices = 10000;    //!< a face of the OBJ with more vertices is refused

    nlohmann::json toJson() const;
};

/** A box of a rig's own body (the hub and housings that hold the cameras), in the rig frame (metres):
X_rig = R X_box + center, the box spanning [-size / 2, size / 2] along each axis of its own frame. */
struct BodyBox {
    cv::Matx33d R = cv::Matx33d::eye();
    cv::Vec3d center = cv::Vec3d(0, 0, 0);
    cv::Vec3d size = cv::Vec3d(0, 0, 0);
};

/** The folder generated textures are cached in for these settings: settings.textureCache, else
defaultTextureCache() when it is writable, else the temp folder's cvomni-textures. */
std::string textureCacheFor(const SceneSettings& settings);

/** The folder of room-photo's photographs (with sky/): $CVOMNI_ROOM_PHOTO_TEXTURES, else the source tree's
render/textures (compiled in). */
std::string roomPhotoTextureDir();

/** What building a scene cost (for the benchmark). */
struct SceneStats {
    double loadSeconds = 0;  //!< the mesh: a built-in scene's, or reading the OBJ, its materials and textures
    double bvhSeconds = 0;   //!< Embree's build of the BVH (geometry buffers and rtcCommitScene)
    size_t embreeBytes = 0;  //!< memory Embree holds after the build (its memory monitor)
    size_t embreePeakBytes = 0; //!< the most Embree held during the build
};

/** Bytes held now and at most (Embree's memory monitor counts them). */
struct MemoryCount {
    std::atomic<long long> now{0}, peak{0};
};

class Scene {
public:
    /** Builds a scene; throws cv::Exception on a missing file or texture, or an unknown name. With a rig body,
    its boxes (textured with generated textures, so that they carry features) are added after everything else
    and move with the rig (placeRigBody); until then they stand in the rig frame = the world frame. */
    explicit Scene(const SceneSettings& settings, const std::vector<BodyBox>& rigBody = {});
    ~Scene();
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    RTCScene rtc() const { return scene_; }
    const TextureLibrary& textures() const { return textures_; }
    const Material& material(unsigned prim) const { return materials_[triMaterial_[prim]]; }
    /** Texture coordinates of a point with barycentrics (b1, b2) on triangle prim. */
    cv::Vec2f uvAt(unsigned prim, float b1, float b2) const;
    /** The gradient of the texture coordinates along the plane of triangle prim: uv(p + dp) = uv(p) + J dp for
    dp in the plane (a zero J for a degenerate triangle). */
    cv::Matx23f uvGradient(unsigned prim) const;
    /** Unit geometric normal of triangle prim (orientation as stored). */
    const cv::Vec3f& normal(unsigned prim) const { return normals_[prim]; }

    cv::Vec3f lightPosition() const { return light_; }
    /** True when the scene is a closed room the cameras must stay inside. */
    bool hasBounds() const { return hasBounds_; }
    cv::Vec3d boundsLo() const { return lo_; }
    cv::Vec3d boundsHi() const { return hi_; }
    const std::vector<Obstacle>& obstacles() const { return obstacles_; }
    size_t triangleCount() const { return tris_.size(); }
    size_t vertexCount() const { return verts_.size(); }
    SceneStats stats() const;

    /** Moves the rig body to a frame's pose, X_rig = R_rw X_world + t_rw, and rebuilds the BVH. Not thread-safe:
    no ray may be traced meanwhile. No effect without a rig body. */
    void placeRigBody(const cv::Matx33d& R_rw, const cv::Vec3d& t_rw);
    /** True when triangle prim belongs to the rig body. */
    bool isRigBody(unsigned prim) const { return bodyTriangles_ > 0 && prim >= bodyFirstTriangle_; }

    /** Throws cv::Exception if a camera centre is outside the room or inside an object (0.05 m margin). */
    void checkCameraPosition(const cv::Vec3d& c, int frame) const;

    // Mesh building (used by the scene builders).
    int addMaterial(const Material& m);
    void addTriangle(const cv::Vec3f& p0, const cv::Vec3f& p1, const cv::Vec3f& p2, const cv::Vec2f& t0,
                     const cv::Vec2f& t1, const cv::Vec2f& t2, int material);
    /** A quad p0 p1 p2 p3 (counter-clockwise seen from the side its normal points to) with uv = local
    metric coordinates / texScale. */
    void addQuad(const cv::Vec3f& p0, const cv::Vec3f& p1, const cv::Vec3f& p2, const cv::Vec3f& p3,
                 float texScale, int material, cv::Vec2f uvOffset = cv::Vec2f(0, 0));

private:
    void buildRoom(const SceneSettings& s);
    void buildRoomPhoto(const SceneSettings& s); // room_photo.cpp
    void loadObj(const std::string& path);
    void addMarker(const cv::Vec4d& m);
    void addRigBody(const std::vector<BodyBox>& boxes);
    void commit();
    void computeNormals(size_t first);

    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    SceneSettings settings_;
    TextureLibrary textures_;
    std::vector<Material> materials_;
    std::vector<cv::Vec3f> verts_;
    std::vector<cv::Vec2f> uvs_;
    std::vector<cv::Vec3i> tris_;
    std::vector<int> triMaterial_;
    std::vector<cv::Vec3f> normals_; //!< of the triangles, computed at the build
    std::vector<Obstacle> obstacles_;
    cv::Vec3f light_ = cv::Vec3f(0, -0.6f, 0);
    bool hasBounds_ = false;
    cv::Vec3d lo_, hi_;
    size_t bodyFirstTriangle_ = 0, bodyTriangles_ = 0, bodyFirstVertex_ = 0;
    std::vector<cv::Vec3d> bodyVertices_; //!< the rig body's vertices in the rig frame
    double loadSeconds_ = 0, bvhSeconds_ = 0;
    MemoryCount embreeMemory_;
};

} // namespace render
} // namespace cvomni

#endif
