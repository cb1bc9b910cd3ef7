# Short programs to copy from. The Python samples (demo.py, calibrate_sequence.py, undistort.py) need no build.
add_executable(calibrate_pair calibrate_pair.cpp)
target_link_libraries(calibrate_pair PRIVATE opencv_omni cvomni_tools)

# calibrate_folder: the pipeline of omni_calibrate from a C++ program (cv::omni::calibrateImages).
add_executable(calibrate_folder calibrate_folder.cpp)
target_link_libraries(calibrate_folder PRIVATE opencv_omni)
if(CVOMNI_BUILD_TESTS AND TARGET omni_render)
  # A 3-frame turntable rendered, calibrated by the sample, calib.json checked (test_calibrate_folder.cmake).
  add_test(NAME sample_calibrate_folder
           COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:omni_render> -DSAMPLE=$<TARGET_FILE:calibrate_folder>
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/sample_calibrate_folder
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/test_calibrate_folder.cmake)
  set_tests_properties(sample_calibrate_folder PROPERTIES TIMEOUT 300)
endif()
