cmake_minimum_required(VERSION 3.18)
project(cvomni VERSION 0.1.0 LANGUAGES CXX)

option(CVOMNI_BUILD_PYTHON "Build the Python package cvomni" ON)
option(CVOMNI_BUILD_RENDER "Build the Embree renderer omni_render" ON)
option(CVOMNI_BUILD_TESTS "Build the tests" ON)
option(CVOMNI_BUILD_PERF "Build the benchmarks" ON)
option(CVOMNI_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CVOMNI_FUZZ "Build the libFuzzer harnesses (clang only; instruments the whole tree with ASan + UBSan)" OFF)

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
if(CVOMNI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CVOMNI_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d features2d imgcodecs video videoio)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

if(CVOMNI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(modules/omni)
# `pip install .` builds the renderer when its Debian packages are there (libembree-dev, libopenimageio-dev) and
# otherwise installs the library and omni_calibrate / omni_convert alone, rather than failing the whole install.
if(SKBUILD AND CVOMNI_BUILD_RENDER)
  find_package(embree 3 QUIET)
  find_package(OpenImageIO QUIET)
  if(NOT embree_FOUND OR NOT OpenImageIO_FOUND)
    message(WARNING "cvomni: Embree or OpenImageIO not found, so the wheel has no omni_render "
                    "(apt-get install libembree-dev libopenimageio-dev, then pip install . again)")
    set(CVOMNI_BUILD_RENDER OFF)
  endif()
endif()
if(CVOMNI_BUILD_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(CVOMNI_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
if(CVOMNI_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
# libFuzzer harnesses (modules/omni/fuzz, render/fuzz) and their corpus-replay tests (ctest -L fuzz).
if(CVOMNI_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_subdirectory(modules/omni/fuzz)
  if(TARGET cvomni_render)
    add_subdirectory(render/fuzz)
  endif()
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

# pip install . (scikit-build-core, pyproject.toml builds the target cvomni_wheel): the Python package and the
# command-line tools, installed as the environment's commands (<venv>/bin). The tools link the cvomni libraries
# statically and OpenCV, Ceres, Embree and OpenImageIO from the system, so they need no RPATH; a wheel built here
# runs where those system libraries are, which is the machine that built it from source.
if(SKBUILD)
  set(CVOMNI_WHEEL_TOOLS)
  foreach(tool omni_calibrate omni_convert omni_render)
    if(TARGET ${tool})
      list(APPEND CVOMNI_WHEEL_TOOLS ${tool})
    endif()
  endforeach()
  add_custom_target(cvomni_wheel DEPENDS cvomni_python ${CVOMNI_WHEEL_TOOLS})
  if(TARGET cvomni_bench_files)
    add_dependencies(cvomni_wheel cvomni_bench_files)
  endif()
  install(TARGETS ${CVOMNI_WHEEL_TOOLS} RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR})
  # omni_render --scene room-photo finds its photographs here (<venv>/share/cvomni/textures) when the source
  # tree it was built from is gone.
  if(TARGET omni_render)
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/render/textures/ DESTINATION ${SKBUILD_DATA_DIR}/share/cvomni/textures)
  endif()
endif()

# Under the sanitizers, the sources that include CLI11 (the tools' command lines) compile at -O0: UBSan's checks
# make the optimiser several times slower on CLI11's templates, and no test spends its time there. Everything
# else keeps the build type's -O1 (the tests' own sources too: at -O0 some run twice as long).
if(CVOMNI_SANITIZE OR CVOMNI_FUZZ)
  foreach(t omni_calibrate omni_convert omni_render cvomni_tools test_cli_parse)
    if(TARGET ${t})
      target_compile_options(${t} PRIVATE -O0)
    endif()
  endforeach()
endif()
