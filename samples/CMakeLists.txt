# Short programs to copy from. The Python samples (demo.py, calibrate_sequence.py, undistort.py) need no build.
add_executable(calibrate_pair calibrate_pair.cpp)
target_link_libraries(calibrate_pair PRIVATE opencv_omni cvomni_tools)
