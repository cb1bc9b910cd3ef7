# libFuzzer harnesses of the library (clang only, -DCVOMNI_FUZZ=ON). The top-level CMakeLists instruments the
# whole tree with -fsanitize=fuzzer-no-link,address,undefined; each harness links libFuzzer's main.
# Each harness also gets a ctest that replays its seed corpus and regressions/ (inputs that once crashed it, kept
# after the fix): `fuzz_X -runs=0 corpus/X regressions/X` executes every file once and fails on any crash.
foreach(name find_omni_essential polyeig image_load camera camera_file)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../src)
  target_link_libraries(fuzz_${name} PRIVATE opencv_omni cvomni_tools)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  if(CVOMNI_BUILD_TESTS)
    add_test(NAME fuzz_${name}_regressions
             COMMAND fuzz_${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz_${name}_regressions PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endforeach()
