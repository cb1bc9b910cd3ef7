# Command-line tools of the library: omni_calibrate (a folder of fisheye images -> calib.json).
find_package(CLI11 REQUIRED)

# The pipeline is the library's (cv::omni::calibrateImages); the app parses, reports and writes the outputs.
add_executable(omni_calibrate omni_calibrate.cpp)
target_link_libraries(omni_calibrate PRIVATE opencv_omni cvomni_tools CLI11::CLI11)

# omni_convert: a calibration file of one tool to another's (opencv2/omni/io.hpp).
add_executable(omni_convert omni_convert.cpp)
target_link_libraries(omni_convert PRIVATE opencv_omni CLI11::CLI11)
