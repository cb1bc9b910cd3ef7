# The Embree fisheye renderer: omni_render and the library cvomni_render it is made of.
# It takes the lens from opencv_omni_camera (the one definition of the division model) and nothing else
# from the estimator.
find_package(embree 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyobjloader REQUIRED)

file(GLOB RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM RENDER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/omni_render.cpp)
add_library(cvomni_render STATIC ${RENDER_SOURCES})
target_include_directories(cvomni_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(cvomni_render PRIVATE CVOMNI_ROOM_PHOTO_TEXTURES="${CMAKE_CURRENT_SOURCE_DIR}/textures")
target_link_libraries(cvomni_render PUBLIC opencv_omni opencv_omni_camera cvomni_tools embree OpenImageIO::OpenImageIO TBB::tbb
                      nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader Threads::Threads)

add_executable(omni_render src/omni_render.cpp)
target_link_libraries(omni_render PRIVATE cvomni_render)
target_link_libraries(omni_render PRIVATE CLI11::CLI11)

if(CVOMNI_BUILD_TESTS)
  include(GoogleTest)
  file(GLOB RENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*.cpp)
  foreach(src ${RENDER_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE cvomni_render GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE CVOMNI_RENDER_EXE="$<TARGET_FILE:omni_render>"
                                               CVOMNI_RENDER_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    add_dependencies(${name} omni_render)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endforeach()
endif()

if(CVOMNI_BUILD_PERF)
  file(GLOB RENDER_PERF CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/perf/*.cpp)
  foreach(src ${RENDER_PERF})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE cvomni_render)
  endforeach()
endif()
