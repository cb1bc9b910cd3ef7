# libFuzzer harness of the renderer's OBJ/MTL scene loader (clang, -DCVOMNI_FUZZ=ON; the top-level CMakeLists
# instruments the whole tree with -fsanitize=fuzzer-no-link,address,undefined). Also a replay test of the seed
# corpus and of every input in regressions/ (crashes found and fixed) that runs in any clang fuzz build.
add_executable(fuzz_scene_loader fuzz_scene_loader.cpp)
target_link_libraries(fuzz_scene_loader PRIVATE cvomni_render)
target_link_options(fuzz_scene_loader PRIVATE -fsanitize=fuzzer)
if(CVOMNI_BUILD_TESTS)
  add_test(NAME fuzz_scene_loader_regressions
           COMMAND fuzz_scene_loader -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/scene_loader
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/scene_loader)
  set_tests_properties(fuzz_scene_loader_regressions PROPERTIES
    ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0:detect_leaks=1;LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/scripts/lsan.supp"
    LABELS fuzz TIMEOUT 300)
endif()
