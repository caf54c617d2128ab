# The harness bodies (fuzz_targets.cc) build in both configurations: with FUZZYGEO_FUZZ as
# libFuzzer executables (build-fuzz, clang), otherwise as fuzz_replay_test, which runs the seed
# corpus and every saved regression input through them in the normal test suite.
add_library(fuzzygeo_fuzz_targets STATIC fuzz_targets.cc)
target_include_directories(fuzzygeo_fuzz_targets PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_fuzz_targets PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_fuzz_targets PUBLIC fuzzygeo_core fuzzygeo_server)

set(FUZZYGEO_FUZZ_HARNESSES
  "mesh_off|FuzzMeshBytes(fuzzygeo::MeshFormat::kOff, bytes)"
  "mesh_obj|FuzzMeshBytes(fuzzygeo::MeshFormat::kObj, bytes)"
  "mesh_ply|FuzzMeshBytes(fuzzygeo::MeshFormat::kPly, bytes)"
  "mesh_stl|FuzzMeshBytes(fuzzygeo::MeshFormat::kStl, bytes)"
  "request|FuzzRequests(bytes)"
  "upload|FuzzUpload(bytes)")

if(FUZZYGEO_FUZZ)
  foreach(h ${FUZZYGEO_FUZZ_HARNESSES})
    string(REPLACE "|" ";" parts "${h}")
    list(GET parts 0 name)
    list(GET parts 1 entry)
    add_executable(${name}_fuzzer fuzzer_entry.cc)
    target_compile_definitions(${name}_fuzzer PRIVATE "FUZZYGEO_FUZZ_ENTRY=${entry}")
    target_link_libraries(${name}_fuzzer PRIVATE fuzzygeo_fuzz_targets)
    target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  endforeach()
else()
  add_executable(fuzz_replay_test fuzz_replay_test.cc)
  target_compile_options(fuzz_replay_test PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(fuzz_replay_test PRIVATE fuzzygeo_fuzz_targets GTest::gtest_main GTest::gmock)
  target_compile_definitions(fuzz_replay_test PRIVATE
    FUZZYGEO_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  gtest_discover_tests(fuzz_replay_test DISCOVERY_TIMEOUT ${FUZZYGEO_DISCOVERY_TIMEOUT}
                       PROPERTIES TIMEOUT ${FUZZYGEO_TEST_TIMEOUT})
endif()

if(NOT FUZZYGEO_FUZZ)
  add_executable(make_seed_corpus make_seed_corpus.cc)
  target_link_libraries(make_seed_corpus PRIVATE fuzzygeo_fuzz_targets)
endif()
