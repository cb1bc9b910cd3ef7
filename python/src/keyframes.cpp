// Python bindings of the keyframe selection of long sequences (opencv2/omni/keyframes.hpp): KeyframeSelector, the
// KeyframeParams as its keyword arguments.
#include "convert.hpp"

#include "opencv2/omni/keyframes.hpp"

#include <memory>

namespace cvomni_py {

using cv::omni::OmniCamera;

void register_keyframes(py::module_& m)
{
    py::class_<cv::omni::KeyframeSelector>(m, "KeyframeSelector", R"doc(
Chooses the keyframes of a sequence (a video) one frame at a time, so that redundant frames are skipped.

Corners detected in a keyframe inside the lens's view field are followed frame to frame by pyramidal
Lucas-Kanade optical flow (forward-backward checked). Through the lens (camera: the current guess, e.g. the
view field with the nominal view angle) every tracked point is a ray; a frame becomes the next keyframe when
fewer than minTrackedFraction of the keyframe's corners are still tracked, when the median angle between the
tracks' rays in the keyframe and now reaches minAngle degrees, or after maxFrameGap frames (0: no limit); the
first frame is always one. Memory does not grow with the sequence; nothing is random.

The keyword arguments are the C++ KeyframeParams: minAngle (degrees, in (0, 180)), minTrackedFraction (in
[0, 1)), maxFrameGap (>= 0), maxCorners (>= 8), minCornerDistance (pixels), winSize (odd, >= 5), maxLevel,
maxBackwardError (pixels), rimMargin (fraction of the radius left out at the rim), mask ((H, W) array,
non-zero = usable pixels, or None).
)doc")
        .def(py::init([](const OmniCamera& camera, double minAngle, double minTrackedFraction, int maxFrameGap,
                         int maxCorners, double minCornerDistance, int winSize, int maxLevel,
                         double maxBackwardError, double rimMargin, const py::object& mask) {
                 cv::omni::KeyframeParams p;
                 p.minAngle = minAngle;
                 p.minTrackedFraction = minTrackedFraction;
                 p.maxFrameGap = maxFrameGap;
                 p.maxCorners = maxCorners;
                 p.minCornerDistance = minCornerDistance;
                 p.winSize = winSize;
                 p.maxLevel = maxLevel;
                 p.maxBackwardError = maxBackwardError;
                 p.rimMargin = rimMargin;
                 if (!mask.is_none()) {
                     const cv::Mat mk = imageFromNumpy(mask, "mask");
                     if (mk.channels() != 1)
                         throw py::value_error("mask must be a 2-d array (non-zero = usable pixels)");
                     p.mask = mk != 0;
                 }
                 return std::make_unique<cv::omni::KeyframeSelector>(camera, p);
             }),
             py::arg("camera"), py::arg("minAngle") = 10.0, py::arg("minTrackedFraction") = 0.5,
             py::arg("maxFrameGap") = 0, py::arg("maxCorners") = 300, py::arg("minCornerDistance") = 10.0,
             py::arg("winSize") = 21, py::arg("maxLevel") = 3, py::arg("maxBackwardError") = 1.0,
             py::arg("rimMargin") = 0.05, py::arg("mask") = py::none())
        .def(
            "add",
            [](cv::omni::KeyframeSelector& self, const ArrayLike& image) -> py::dict {
                const cv::Mat img = unsignedOrFloatImageFromNumpy(image, "image", "KeyframeSelector.add");
                cv::omni::KeyframeDecision d;
                {
                    py::gil_scoped_release release;
                    d = self.add(img);
                }
                py::dict out;
                out["keyframe"] = d.keyframe;
                out["frame"] = d.frame;
                out["medianAngle"] = d.medianAngle;
                out["tracked"] = d.tracked;
                out["detected"] = d.detected;
                out["reason"] = std::string(d.reason);
                return out;
            },
            py::arg("image"), R"doc(
Adds the next frame ((H, W) or (H, W, C) array, C = 1, 3 (BGR) or 4, uint8, uint16 or float in [0, 1]; every
frame of one size) and returns what was measured: {"keyframe": bool, "frame": its index, "medianAngle": the
median ray displacement (degrees) of the tracks since the last keyframe, "tracked", "detected" (the corners of
the last keyframe, the new one's for a keyframe), "reason": "first", "angle", "tracks", "gap" or ""}.
Raises ValueError on an empty image or one of another size than the first frame or the mask.
)doc")
        .def_property_readonly(
            "frames", &cv::omni::KeyframeSelector::frames, "The number of frames added so far.")
        .def_property_readonly(
            "keyframes", [](const cv::omni::KeyframeSelector& s) { return s.keyframes(); },
            "The indices (among the frames added) of the keyframes so far, increasing.");
}

} // namespace cvomni_py
