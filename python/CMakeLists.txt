# The Python package cvomni: the extension module cvomni._cvomni (pybind11, python/src/*.cpp) next to a copy
# of the pure-Python modules (python/cvomni/*.py), in <build>/python/cvomni, so that
#   PYTHONPATH=<build>/python python -c "import cvomni"
# works after `make build`; `pip install .` (pyproject.toml, scikit-build-core) installs the same files.
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.12 CONFIG REQUIRED)

set(CVOMNI_PY_OUT ${CMAKE_BINARY_DIR}/python/cvomni)

file(GLOB CVOMNI_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(_cvomni MODULE ${CVOMNI_PY_SOURCES})
target_link_libraries(_cvomni PRIVATE opencv_omni)
set_target_properties(_cvomni PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CVOMNI_PY_OUT}
  CXX_VISIBILITY_PRESET hidden)

# While the estimator is being written, bind a function only once a library source defines it (a definition
# starts a line: "Mat findOmniEssential(" in namespace cv::omni). Sources are configure dependencies until
# all are there, so the bindings appear at the next build after the definitions land.
file(GLOB _omni_lib_sources ${PROJECT_SOURCE_DIR}/modules/omni/src/*.cpp)
set(_missing FALSE)
foreach(pair "POLYEIG;polyeig" "FIND_OMNI_ESSENTIAL;findOmniEssential" "RECOVER_OMNI_POSE;recoverOmniPose"
             "OMNI_EPIPOLAR_ERROR;omniEpipolarError")
  list(GET pair 0 macro)
  list(GET pair 1 fn)
  set(found FALSE)
  foreach(src ${_omni_lib_sources})
    file(STRINGS ${src} hit REGEX "^[A-Za-z_:<>]+ +(cv::)?(omni::)?${fn}\\(")
    if(hit)
      set(found TRUE)
    endif()
  endforeach()
  if(found)
    target_compile_definitions(_cvomni PRIVATE CVOMNI_PY_HAVE_${macro})
  else()
    set(_missing TRUE)
    message(STATUS "cvomni python: ${fn} not defined in modules/omni/src yet, not bound")
  endif()
endforeach()
if(_missing)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_omni_lib_sources})
endif()

# The pure-Python part, copied at build time (not configure time), so edits show up after `make build`.
file(GLOB CVOMNI_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/cvomni/py.typed)
set(_copied)
foreach(f ${CVOMNI_PY_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${CVOMNI_PY_OUT}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${CVOMNI_PY_OUT}/${name}
    DEPENDS ${f} COMMENT "cvomni: copying ${name}" VERBATIM)
  list(APPEND _copied ${CVOMNI_PY_OUT}/${name})
endforeach()
add_custom_target(cvomni_python_files ALL DEPENDS ${_copied})
add_dependencies(_cvomni cvomni_python_files)
add_custom_target(cvomni_python ALL DEPENDS _cvomni cvomni_python_files)

if(SKBUILD)
  install(TARGETS _cvomni LIBRARY DESTINATION cvomni)
  install(FILES ${CVOMNI_PY_FILES} DESTINATION cvomni)
endif()
