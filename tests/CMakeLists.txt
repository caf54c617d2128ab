include(GoogleTest)

add_library(fuzzygeo_test_support STATIC test_data.cc)
target_include_directories(fuzzygeo_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzzygeo_test_support PUBLIC fuzzygeo_core GTest::gtest)
target_compile_definitions(fuzzygeo_test_support PRIVATE
  FUZZYGEO_DEFAULT_DATA_DIR="${FUZZYGEO_DEFAULT_DATA_DIR}")

# Per-test timeouts; sanitized code (FUZZYGEO_SANITIZE, scripts/test.sh's build-asan) runs
# 2-5x slower, so its tests get more time rather than being skipped.
if(FUZZYGEO_SANITIZE)
  set(FUZZYGEO_TEST_TIMEOUT 1800)
  set(FUZZYGEO_DISCOVERY_TIMEOUT 180)
else()
  set(FUZZYGEO_TEST_TIMEOUT 600)
  set(FUZZYGEO_DISCOVERY_TIMEOUT 60)
endif()

function(fuzzygeo_test name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(${name} PRIVATE fuzzygeo_test_support fuzzygeo_core GTest::gtest_main
                        GTest::gmock)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT ${FUZZYGEO_DISCOVERY_TIMEOUT}
                       PROPERTIES TIMEOUT ${FUZZYGEO_TEST_TIMEOUT})
endfunction()

fuzzygeo_test(mesh_test mesh/mesh_test.cc mesh/mesh_io_test.cc mesh/mesh_readers_test.cc)
target_compile_definitions(mesh_test PRIVATE FUZZYGEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fuzzygeo_test(geodesic_test geodesic/geodesic_test.cc geodesic/fuzzy_geodesic_test.cc
              geodesic/spectral_distance_test.cc geodesic/stretched_star_test.cc)
fuzzygeo_test(io_test io/field_io_test.cc io/correspondence_page_test.cc)
target_link_libraries(io_test PRIVATE nlohmann_json::nlohmann_json)
fuzzygeo_test(util_test util/sparse_cholesky_test.cc util/sparse_ldlt_pivots_test.cc
  util/stop_condition_test.cc util/workspace_pool_test.cc)
target_link_libraries(util_test PRIVATE fuzzygeo_cholmod)  # SuiteSparse_config (huge pages)
fuzzygeo_test(eval_stats_test eval/manifest_test.cc eval/figure5_test.cc
              eval/benchmark_error_test.cc eval/dense_benchmark_test.cc)
target_link_libraries(eval_stats_test PRIVATE fuzzygeo_eval nlohmann_json::nlohmann_json)
# Generated shapes with a known correspondence as a SHREC'07-shaped data folder (eval --auto).
add_library(fuzzygeo_generated_benchmark STATIC eval/generated_benchmark.cc)
target_include_directories(fuzzygeo_generated_benchmark PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_generated_benchmark PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_generated_benchmark PUBLIC fuzzygeo_core)
fuzzygeo_test(eval_auto_test eval/auto_eval_test.cc)
target_link_libraries(eval_auto_test PRIVATE fuzzygeo_eval fuzzygeo_generated_benchmark
                      nlohmann_json::nlohmann_json)

if(TARGET fuzzygeo_server)
  add_library(fuzzygeo_server_test_support STATIC server/server_process.cc)
  target_include_directories(fuzzygeo_server_test_support PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(fuzzygeo_server_test_support PUBLIC GTest::gtest)
  target_compile_definitions(fuzzygeo_server_test_support PRIVATE
    FUZZYGEO_SERVER_BINARY="$<TARGET_FILE:fuzzygeo-server>"
    FUZZYGEO_CLI_BINARY="$<TARGET_FILE:fuzzygeo>")
  fuzzygeo_test(server_test server/store_cache_test.cc server/lanes_test.cc
                server/proto_options_test.cc server/process_memory_test.cc)
  target_link_libraries(server_test PRIVATE fuzzygeo_server fuzzygeo_server_test_support)
  # scripts/cluster.sh drives PostgreSQL, replicas and nginx on loopback for the store and
  # cluster tests.
  add_library(fuzzygeo_cluster_test_support STATIC server/loopback_cluster.cc)
  target_link_libraries(fuzzygeo_cluster_test_support PUBLIC fuzzygeo_server_test_support
                        PRIVATE PkgConfig::LIBPQ)
  target_compile_definitions(fuzzygeo_cluster_test_support PRIVATE
    FUZZYGEO_SERVER_BINARY="$<TARGET_FILE:fuzzygeo-server>"
    FUZZYGEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # One PostgreSQL on loopback for the store tests (ctest fixture "postgres"; initdb and start
  # take ~3 s, too long to repeat in each test process). Without PostgreSQL installed the
  # setup only says so and the tests skip (or fail under CI=true).
  # Under /tmp, not the build folder: the postgres user must reach it, and a checkout under
  # /root is closed to it. One folder per build folder.
  string(MD5 FUZZYGEO_BUILD_HASH "${CMAKE_BINARY_DIR}")
  string(SUBSTRING "${FUZZYGEO_BUILD_HASH}" 0 12 FUZZYGEO_BUILD_HASH)
  set(FUZZYGEO_TEST_POSTGRES_DIR /tmp/fuzzygeo-test-postgres-${FUZZYGEO_BUILD_HASH})
  set(FUZZYGEO_CLUSTER_SH ${PROJECT_SOURCE_DIR}/scripts/cluster.sh)
  add_test(NAME postgres_start COMMAND bash -c
    "bash '${FUZZYGEO_CLUSTER_SH}' down '${FUZZYGEO_TEST_POSTGRES_DIR}' >/dev/null 2>&1; \
     rm -rf '${FUZZYGEO_TEST_POSTGRES_DIR}'; \
     if ! ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1; then \
       echo 'PostgreSQL not installed: the store tests that need it will skip'; exit 0; fi; \
     bash '${FUZZYGEO_CLUSTER_SH}' postgres-up '${FUZZYGEO_TEST_POSTGRES_DIR}'")
  add_test(NAME postgres_stop COMMAND bash -c
    "[ ! -d '${FUZZYGEO_TEST_POSTGRES_DIR}' ] || bash '${FUZZYGEO_CLUSTER_SH}' down '${FUZZYGEO_TEST_POSTGRES_DIR}'")
  set_tests_properties(postgres_start PROPERTIES FIXTURES_SETUP postgres LABELS postgres)
  set_tests_properties(postgres_stop PROPERTIES FIXTURES_CLEANUP postgres LABELS postgres)
  add_executable(mesh_store_test server/mesh_store_test.cc)
  target_compile_options(mesh_store_test PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(mesh_store_test PRIVATE fuzzygeo_test_support fuzzygeo_server
                        fuzzygeo_client fuzzygeo_cluster_test_support GTest::gtest_main GTest::gmock
                        PkgConfig::LIBPQ)
  add_dependencies(mesh_store_test fuzzygeo-server)
  gtest_discover_tests(mesh_store_test DISCOVERY_TIMEOUT ${FUZZYGEO_DISCOVERY_TIMEOUT}
                       PROPERTIES TIMEOUT ${FUZZYGEO_TEST_TIMEOUT} FIXTURES_REQUIRED postgres
                       ENVIRONMENT FUZZYGEO_TEST_POSTGRES=${FUZZYGEO_TEST_POSTGRES_DIR})
  # The loopback cluster (PostgreSQL, three replicas, nginx): label "cluster",
  # ctest --test-dir build -L cluster. Each test starts a cluster of its own.
  add_executable(cluster_test server/cluster_test.cc)
  target_compile_options(cluster_test PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(cluster_test PRIVATE fuzzygeo_test_support fuzzygeo_client
                        fuzzygeo_cluster_test_support GTest::gtest_main GTest::gmock)
  add_dependencies(cluster_test fuzzygeo-server)
  gtest_discover_tests(cluster_test DISCOVERY_TIMEOUT ${FUZZYGEO_DISCOVERY_TIMEOUT}
                       PROPERTIES TIMEOUT ${FUZZYGEO_TEST_TIMEOUT} LABELS "cluster;server")
  fuzzygeo_test(integration_test server/integration_test.cc)
  target_link_libraries(integration_test PRIVATE fuzzygeo_server_test_support fuzzygeo_test_support)
  add_dependencies(integration_test fuzzygeo-server fuzzygeo)
  fuzzygeo_test(match_shapes_test server/match_shapes_test.cc)
  target_link_libraries(match_shapes_test PRIVATE fuzzygeo_server_test_support
                        fuzzygeo_generated_benchmark nlohmann_json::nlohmann_json)
  add_dependencies(match_shapes_test fuzzygeo-server fuzzygeo)
  fuzzygeo_test(limits_test server/limits_test.cc)
  target_link_libraries(limits_test PRIVATE fuzzygeo_server_test_support fuzzygeo_proto)
  add_dependencies(limits_test fuzzygeo-server fuzzygeo)
  # The viewer page in headless Chromium (about 5 s per screenshot).
  fuzzygeo_test(viewer_browser_test io/viewer_browser_test.cc)
  target_link_libraries(viewer_browser_test PRIVATE fuzzygeo_server_test_support PNG::PNG)
  add_dependencies(viewer_browser_test fuzzygeo-server fuzzygeo)
  fuzzygeo_test(client_test client/mesh_id_cache_test.cc)
  target_link_libraries(client_test PRIVATE fuzzygeo_server_test_support fuzzygeo_client)
  add_dependencies(client_test fuzzygeo-server fuzzygeo)
  # The Python client (client/python, built into build/python) against the real server, with
  # Debian's interpreter and pytest; the server's exit status is checked (tests/python/conftest.py).
  add_test(NAME PythonClient
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(PythonClient PROPERTIES TIMEOUT ${FUZZYGEO_TEST_TIMEOUT} ENVIRONMENT
    "PYTHONPATH=${FUZZYGEO_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;FUZZYGEO_SERVER_BINARY=$<TARGET_FILE:fuzzygeo-server>")
  # A second language: Node's @grpc/grpc-js (tests/node, installed by scripts/install-deps.sh
  # with npm ci) calls the server through the descriptor set generated here.
  set(FUZZYGEO_DESCRIPTORS ${CMAKE_CURRENT_BINARY_DIR}/fuzzygeo_v1.desc)
  add_custom_command(OUTPUT ${FUZZYGEO_DESCRIPTORS}
    COMMAND protobuf::protoc -I ${PROJECT_SOURCE_DIR}/proto --include_imports
            --descriptor_set_out=${FUZZYGEO_DESCRIPTORS} fuzzygeo/v1/service.proto
    DEPENDS ${PROJECT_SOURCE_DIR}/proto/fuzzygeo/v1/service.proto VERBATIM)
  add_custom_target(fuzzygeo_descriptors ALL DEPENDS ${FUZZYGEO_DESCRIPTORS})
  find_program(FUZZYGEO_NODE node)
  if(FUZZYGEO_NODE)
    add_test(NAME NodeClient COMMAND ${FUZZYGEO_NODE} upload_and_geometry_test.js
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/node)
    set_tests_properties(NodeClient PROPERTIES TIMEOUT 120 ENVIRONMENT
      "FUZZYGEO_DESCRIPTORS=${FUZZYGEO_DESCRIPTORS};FUZZYGEO_SERVER_BINARY=$<TARGET_FILE:fuzzygeo-server>")
  else()
    message(WARNING "node not found: NodeClient test skipped (scripts/install-deps.sh installs it)")
  endif()
  fuzzygeo_test(access_test server/access_test.cc)
  target_link_libraries(access_test PRIVATE fuzzygeo_server_test_support fuzzygeo_client)
  target_compile_definitions(access_test PRIVATE
    FUZZYGEO_SERVER_BINARY="$<TARGET_FILE:fuzzygeo-server>")
  add_dependencies(access_test fuzzygeo-server fuzzygeo)
  fuzzygeo_test(validation_test server/validation_test.cc)
  target_link_libraries(validation_test PRIVATE fuzzygeo_server_test_support fuzzygeo_client)
  add_dependencies(validation_test fuzzygeo-server)
  fuzzygeo_test(pressure_test server/pressure_test.cc)
  target_link_libraries(pressure_test PRIVATE fuzzygeo_server_test_support fuzzygeo_client
                        fuzzygeo_reflection_proto)
  add_dependencies(pressure_test fuzzygeo-server)
  fuzzygeo_test(concurrency_test server/concurrency_test.cc)
  target_link_libraries(concurrency_test PRIVATE fuzzygeo_server_test_support fuzzygeo_client)
  add_dependencies(concurrency_test fuzzygeo-server)
  # SIGKILLs the real server at least 50 times mid-upload, until 20 kills landed inside a
  # write: 16-35 s on 2 cores (sanitized: allow 5x+).
  # Label "crash": ctest -L crash.
  if(FUZZYGEO_SANITIZE)
    set(FUZZYGEO_CRASH_TEST_TIMEOUT 900)
  else()
    set(FUZZYGEO_CRASH_TEST_TIMEOUT 180)
  endif()
  add_executable(crash_safety_test server/crash_safety_test.cc)
  target_compile_options(crash_safety_test PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(crash_safety_test PRIVATE fuzzygeo_server_test_support fuzzygeo_client
                        fuzzygeo_core GTest::gtest_main)
  add_dependencies(crash_safety_test fuzzygeo-server)
  gtest_discover_tests(crash_safety_test DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${FUZZYGEO_CRASH_TEST_TIMEOUT} LABELS "crash;server")
  # Runs README.md's console sessions against the real server and CLI (label "readme"). The
  # README is a dependency of the test's object, so the build after an edit of README.md
  # rebuilds the test and lists its sessions again: a new block is a new test case.
  add_executable(readme_sessions_test readme/readme_sessions_test.cc)
  set_property(SOURCE readme/readme_sessions_test.cc APPEND PROPERTY OBJECT_DEPENDS
               ${PROJECT_SOURCE_DIR}/README.md)
  target_compile_options(readme_sessions_test PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(readme_sessions_test PRIVATE fuzzygeo_server_test_support absl::strings
                        GTest::gtest_main GTest::gmock)
  target_compile_definitions(readme_sessions_test PRIVATE
    FUZZYGEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FUZZYGEO_CLI_BINARY="$<TARGET_FILE:fuzzygeo>")
  add_dependencies(readme_sessions_test fuzzygeo-server fuzzygeo)
  gtest_discover_tests(readme_sessions_test DISCOVERY_TIMEOUT ${FUZZYGEO_DISCOVERY_TIMEOUT}
                       PROPERTIES TIMEOUT ${FUZZYGEO_TEST_TIMEOUT} LABELS "readme;server")
endif()
fuzzygeo_test(spectral_test spectral/laplace_beltrami_test.cc)
fuzzygeo_test(features_test features/heat_kernel_signature_test.cc
              features/persistence_test.cc features/feature_points_test.cc
              features/hks_descriptor_test.cc)
fuzzygeo_test(features_shrec07_test features/features_shrec07_test.cc)
target_link_libraries(features_shrec07_test PRIVATE fuzzygeo_eval)
fuzzygeo_test(ic_test ic/intersection_configuration_test.cc ic/scorer_test.cc)
fuzzygeo_test(cancellation_test pipeline/cancellation_test.cc)
fuzzygeo_test(search_test search/permutation_ranking_test.cc search/beam_search_test.cc
              search/shrec07_ranking_test.cc)
target_link_libraries(search_test PRIVATE fuzzygeo_eval)
add_subdirectory(layering)
fuzzygeo_test(eval_test eval/landmarks_test.cc eval/report_viewer_test.cc)
target_link_libraries(eval_test PRIVATE fuzzygeo_eval nlohmann_json::nlohmann_json)
fuzzygeo_test(match_test match/dense_map_test.cc match/dense_sampling_test.cc
              match/dense_proxy_test.cc match/dense_match_test.cc match/dense_distortion_test.cc
              match/sparse_correspondence_test.cc match/sparse_orientation_test.cc)
target_link_libraries(match_test PRIVATE fuzzygeo_match)
if(TARGET fuzzygeo_server)
  add_subdirectory(fuzz)  # fuzz_replay_test and the seed corpus generator
endif()
