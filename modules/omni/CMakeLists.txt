# The cv::omni library.
# opencv_omni_camera is the lens alone (camera.cpp): the renderer links only that, the one definition of the
# lens. opencv_omni is everything else; its sources are globbed so that one concept = one file can be added
# without editing this file.
add_library(opencv_omni_camera STATIC src/camera.cpp src/lens_models.cpp)
target_include_directories(opencv_omni_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                              PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(opencv_omni_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(opencv_omni_camera PUBLIC ${OpenCV_LIBS})

file(GLOB_RECURSE OMNI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM OMNI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/camera.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/lens_models.cpp)
add_library(opencv_omni STATIC ${OMNI_SOURCES})
target_include_directories(opencv_omni PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(nlohmann_json 3 REQUIRED)
# writeCamera writes through the tools' one output writer (tools/safe_output.hpp).
target_link_libraries(opencv_omni PUBLIC opencv_omni_camera PRIVATE Eigen3::Eigen Threads::Threads nlohmann_json::nlohmann_json
                      cvomni_tools)
# The many-view bundle adjustment (bundle_adjustment.cpp) uses Ceres (Debian's libceres-dev).
find_package(Ceres REQUIRED)
target_link_libraries(opencv_omni PRIVATE Ceres::ceres)
# LAPACK's dggev: the QZ of polyeig (polyeig.cpp).
find_package(LAPACK REQUIRED)
target_link_libraries(opencv_omni PRIVATE ${LAPACK_LIBRARIES})

# One test program per test/*.cpp (test_<name>), so a test is built and run beside the code it tests.
if(CVOMNI_BUILD_TESTS)
  include(GoogleTest)
  file(GLOB OMNI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*.cpp)
  foreach(src ${OMNI_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(${name} PRIVATE opencv_omni Eigen3::Eigen GTest::gtest GTest::gtest_main)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endforeach()
endif()

# One benchmark program per perf/*.cpp (perf_<name>): they print timings, they are not tests.
if(CVOMNI_BUILD_PERF)
  file(GLOB OMNI_PERF CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/perf/*.cpp)
  foreach(src ${OMNI_PERF})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(${name} PRIVATE opencv_omni Eigen3::Eigen)
  endforeach()
endif()

# Code of the command-line tools only (not part of opencv_omni).
add_subdirectory(tools)

# Command-line tools (omni_calibrate).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/CMakeLists.txt)
  add_subdirectory(apps)
endif()
