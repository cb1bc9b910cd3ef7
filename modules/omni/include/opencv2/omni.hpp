// cvomni: self-calibration of omnidirectional cameras from epipolar geometry.
#ifndef OPENCV_OMNI_HPP
#define OPENCV_OMNI_HPP

/** @defgroup omni Omnidirectional camera model from epipolar geometry

Micusik and Pajdla, "Estimation of omnidirectional camera model from epipolar geometry", CVPR 2003:
the lens of a camera with a view angle above 180 degrees, and its relative motion, from point
correspondences between views of a rigid scene, without a calibration target.
*/

#include "opencv2/omni/options.hpp"
#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/io.hpp"
#include "opencv2/omni/polyeig.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/motion_selection.hpp"
#include "opencv2/omni/minimal_solvers.hpp"
#include "opencv2/omni/sequence.hpp"
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/view_field.hpp"
#include "opencv2/omni/undistort.hpp"
#include "opencv2/omni/features.hpp"
#include "opencv2/omni/guided_matching.hpp"
#include "opencv2/omni/calibrate.hpp"
#include "opencv2/omni/rig.hpp"
#include "opencv2/omni/panorama.hpp"

#include "opencv2/omni/keyframes.hpp"

#endif
