include(GoogleTest)

add_library(fuzzygeo_test_support STATIC test_data.cc)
target_include_directories(fuzzygeo_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzzygeo_test_support PUBLIC fuzzygeo_core GTest::gtest)
target_compile_definitions(fuzzygeo_test_support PRIVATE
  FUZZYGEO_DEFAULT_DATA_DIR="${FUZZYGEO_DEFAULT_DATA_DIR}")

function(fuzzygeo_test name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(${name} PRIVATE fuzzygeo_test_support fuzzygeo_core GTest::gtest_main
                        GTest::gmock)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

fuzzygeo_test(mesh_test mesh/mesh_test.cc mesh/mesh_io_test.cc)
fuzzygeo_test(geodesic_test geodesic/geodesic_test.cc geodesic/fuzzy_geodesic_test.cc)
fuzzygeo_test(io_test io/field_io_test.cc)
fuzzygeo_test(ic_test ic/intersection_configuration_test.cc ic/scorer_test.cc)
fuzzygeo_test(search_test search/permutation_ranking_test.cc search/beam_search_test.cc
              search/shrec07_ranking_test.cc)
fuzzygeo_test(eval_test eval/landmarks_test.cc)
