# The Python package cvomni: the extension module cvomni._cvomni (pybind11, python/src/*.cpp) next to a copy
# of the pure-Python modules (python/cvomni/*.py), in <build>/python/cvomni, so that
#   PYTHONPATH=<build>/python python -c "import cvomni"
# works after `make build`; `pip install .` (pyproject.toml, scikit-build-core) installs the same files.
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.13 CONFIG REQUIRED)  # py::typing::Union, Optional

set(CVOMNI_PY_OUT ${CMAKE_BINARY_DIR}/python/cvomni)

file(GLOB CVOMNI_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# TEMPORARY until the lens models are merged (interop.cpp binds readCamera / writeCamera).
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/modules/omni/include/opencv2/omni/lens.hpp)
  list(REMOVE_ITEM CVOMNI_PY_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/interop.cpp)
  add_compile_definitions(CVOMNI_NO_INTEROP)
endif()
pybind11_add_module(_cvomni MODULE ${CVOMNI_PY_SOURCES})
target_link_libraries(_cvomni PRIVATE opencv_omni)
set_target_properties(_cvomni PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CVOMNI_PY_OUT}
  CXX_VISIBILITY_PRESET hidden)

# The pure-Python part (subpackages too, e.g. cvomni.bench), copied at build time (not configure time), so
# edits show up after `make build`.
file(GLOB_RECURSE CVOMNI_PY_FILES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/cvomni
     ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/*.py ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/py.typed)
list(FILTER CVOMNI_PY_FILES EXCLUDE REGEX "__pycache__")
set(_copied)
foreach(rel ${CVOMNI_PY_FILES})
  add_custom_command(OUTPUT ${CVOMNI_PY_OUT}/${rel}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/${rel} ${CVOMNI_PY_OUT}/${rel}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/${rel} COMMENT "cvomni: copying ${rel}" VERBATIM)
  list(APPEND _copied ${CVOMNI_PY_OUT}/${rel})
endforeach()
add_custom_target(cvomni_python_files ALL DEPENDS ${_copied})
add_dependencies(_cvomni cvomni_python_files)
add_custom_target(cvomni_python ALL DEPENDS _cvomni cvomni_python_files)

# `cmake --build <build> --target cvomni_stubs` regenerates python/cvomni/_cvomni.pyi (pybind11-stubgen).
add_custom_target(cvomni_stubs
  COMMAND ${CMAKE_COMMAND} -E env PYTHON=${Python_EXECUTABLE} bash ${PROJECT_SOURCE_DIR}/scripts/gen_stubs.sh
          ${CMAKE_BINARY_DIR}
  DEPENDS cvomni_python VERBATIM)

# pip install . (scikit-build-core): the pure-Python files come from wheel.packages in pyproject.toml, the
# extension from here.
if(SKBUILD)
  install(TARGETS _cvomni LIBRARY DESTINATION cvomni)
endif()
