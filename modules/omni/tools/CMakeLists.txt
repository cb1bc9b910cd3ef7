# cvomni_tools: code of the command-line tools only (omni_calibrate, omni_render, the samples), not of the public
# library opencv_omni: the one output writer (safe_output), the lock of an output folder (folder_lock), the checks
# of an image file before it is decoded (image_limits, exr_header), the strict parsing of command-line numbers
# (cli_parse) and the removal of temporaries on a signal (interrupt_cleanup.hpp).
find_package(CLI11 REQUIRED)
add_library(cvomni_tools STATIC safe_output.cpp folder_lock.cpp image_limits.cpp cli_parse.cpp exr_header.cpp)
target_include_directories(cvomni_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(cvomni_tools SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(cvomni_tools PUBLIC ${OpenCV_LIBS} CLI11::CLI11)

if(CVOMNI_BUILD_TESTS)
  include(GoogleTest)
  file(GLOB TOOLS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*.cpp)
  foreach(src ${TOOLS_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE cvomni_tools GTest::gtest GTest::gtest_main)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endforeach()
endif()
