# Command-line tools of the library: omni_calibrate (a folder of fisheye images -> calib.json).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(omni_calibrate omni_calibrate.cpp)
target_link_libraries(omni_calibrate PRIVATE opencv_omni cvomni_tools CLI11::CLI11 nlohmann_json::nlohmann_json)
# image_features.hpp
target_include_directories(omni_calibrate PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)

# omni_convert: a calibration file of one tool to another's (opencv2/omni/io.hpp).
add_executable(omni_convert omni_convert.cpp)
target_link_libraries(omni_convert PRIVATE opencv_omni CLI11::CLI11)
