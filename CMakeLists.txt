cmake_minimum_required(VERSION 3.18)
project(cvomni VERSION 0.1.0 LANGUAGES CXX)

option(CVOMNI_BUILD_PYTHON "Build the Python package cvomni" ON)
option(CVOMNI_BUILD_RENDER "Build the Embree renderer omni_render" ON)
option(CVOMNI_BUILD_TESTS "Build the tests" ON)
option(CVOMNI_BUILD_PERF "Build the benchmarks" ON)
option(CVOMNI_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)
if(CVOMNI_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d features2d imgcodecs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

if(CVOMNI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(modules/omni)
if(CVOMNI_BUILD_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(CVOMNI_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
if(CVOMNI_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/samples/CMakeLists.txt)
  add_subdirectory(samples)
endif()
# The benchmark subpackage cvomni.bench (python/cvomni/bench/*.py: python -m cvomni.bench), copied beside the
# package at build time like the rest of the pure-Python part (python/CMakeLists.txt copies only cvomni/*.py).
if(CVOMNI_BUILD_PYTHON AND TARGET cvomni_python AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/cvomni/bench)
  file(GLOB CVOMNI_BENCH_PY CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/cvomni/bench/*.py)
  add_custom_target(cvomni_bench_files ALL
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/python/cvomni/bench
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CVOMNI_BENCH_PY} ${CMAKE_BINARY_DIR}/python/cvomni/bench
    DEPENDS ${CVOMNI_BENCH_PY} COMMENT "cvomni: copying cvomni/bench" VERBATIM)
  if(SKBUILD)
    install(FILES ${CVOMNI_BENCH_PY} DESTINATION cvomni/bench)
  endif()
endif()
