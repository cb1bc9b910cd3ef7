// calibrate_folder: a folder of fisheye images of a rigid scene in, the calibrated camera, motions and poses out.
//   calibrate_folder IMAGES_DIR FOV_DEG calib.json      e.g. build/bin/calibrate_folder build/demo/render/images 183 c.json
#include <opencv2/omni.hpp>

#include <cstdlib>
#include <iostream>

int main(int argc, char** argv)
{
    if (argc != 4)
        return std::cerr << "usage: calibrate_folder IMAGES_DIR FOV_DEG calib.json\n", 2;
    cv::omni::CalibrateImagesParams params;
    params.fov = std::atof(argv[2]);  // the lens's nominal view angle (degrees): the only prior
    try {
        const cv::omni::CalibrateImagesResult r = cv::omni::calibrateImages(argv[1], params, [](const auto& p) {
            if (p.kind != cv::omni::CALIBRATE_ITEM)
                std::cerr << p.message << "\n";  // the stages and the warnings
        });
        cv::omni::writeCalibration(r, argv[3]);
        std::cout << "a " << r.camera.a << ", b " << r.camera.b << ", view angle " << r.camera.fov << " deg, "
                  << r.pairs.size() << " pairs, " << r.frames.size() << " frames\n";
    } catch (const cv::Exception& e) {
        return std::cerr << "calibrate_folder: " << e.err << "\n", 1;
    }
}
