// A rendered sequence: the settings of omni_render and the loop that writes the output folder
// (architecture.md, "Files"): images/, depth/, correspondences/ (+ correspondences_noisy/), ground_truth.json.
#ifndef CVOMNI_RENDER_SEQUENCE_HPP
#define CVOMNI_RENDER_SEQUENCE_HPP

#include "motion.hpp"
#include "photometry.hpp"
#include "render_camera.hpp"
#include "scene.hpp"

#include <cmath>
#include <string>

namespace cvomni {
namespace render {

struct RenderSettings {
    SceneSettings scene;
    MotionSettings motion;
    std::string model = "division";
    int width = 1024, height = 1024;
    double fov = 183;        //!< degrees
    double radius = std::nan(""); //!< view-field radius in pixels; NaN -> 0.48 min(width, height)
    double b = 0;
    std::vector<double> params; //!< the lens's parameters for the models of cv::omni beyond division (--params)
    std::string lensFile;       //!< a camera file (--lens; any file cv::omni::readCamera reads)
    std::string rig;            //!< --rig: "ring4", "dual" or a rig file; empty = one camera (rig.hpp)
    bool fovGiven = false;      //!< --fov was given (for --params: the view field reaches fov / 2)
    cv::Point2d center = cv::Point2d(-1, -1); //!< negative -> (width / 2, height / 2)
    cv::Matx22d affine = cv::Matx22d::eye();  //!< fisheye: OmniCamera::affine (view-field ellipse -> circle)
    PhotometrySettings photometry;            //!< vignetting, glare, sensor noise, JPEG
    double motionBlur = 0;   //!< exposure as a fraction of the frame step, in [0, 1] (renderer.hpp, MotionBlur)
    int spp = 2;
    uint64_t seed = 0;
    std::string out = "render_out";
    bool allPairs = false;   //!< correspondences for every pair i < j, not only consecutive ones
    int points = 500;        //!< correspondences per pair (at most)
    double matchNoise = 0;   //!< sigma of the pixel noise of correspondences_noisy/, px (--match-noise)
    double outliers = 0;     //!< fraction of outliers in correspondences_noisy/
    int threads = 0;         //!< 0 = all cores
    bool quiet = false;      //!< no progress bar

    /** The camera these settings describe (throws cv::Exception on nonsensical parameters). */
    RenderCamera camera() const;
    /** Throws cv::Exception with a message saying what is wrong (checks everything that needs no scene). */
    void validate() const;
};

struct RenderedFrame;

/** True for the names omni_render gives a frame's files: "<6 digits>.png|jpg|exr". */
bool isFrameName(const std::string& name);

/** Writes a rendered frame's image: developed through the photometry (photometry.hpp) when it changes the
radiance, as PNG or as JPEG of photometry.jpeg. */
void writeFrameImage(const std::string& path, const RenderedFrame& f, const RenderCamera& cam,
                     const PhotometrySettings& photometry, uint64_t seed, int frame);

/** Renders the sequence (or, with settings.rig, the rig's sequence: rig_sequence.hpp) into settings.out; throws cv::Exception on bad settings, missing files, or an
unwritable output folder. */
void renderSequence(const RenderSettings& settings);

} // namespace render
} // namespace cvomni

#endif
