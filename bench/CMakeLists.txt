add_library(fuzzygeo_bench_support STATIC bench_util.cc)
target_include_directories(fuzzygeo_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzzygeo_bench_support PUBLIC fuzzygeo_core absl::str_format
                      absl::flat_hash_map)
target_compile_definitions(fuzzygeo_bench_support PRIVATE
  FUZZYGEO_DEFAULT_DATA_DIR="${FUZZYGEO_DEFAULT_DATA_DIR}")

add_executable(geodesic_bench geodesic_bench.cc)
target_link_libraries(geodesic_bench PRIVATE fuzzygeo_bench_support)

add_executable(features_shrec07 features_shrec07.cc)
target_link_libraries(features_shrec07 PRIVATE fuzzygeo_bench_support fuzzygeo_eval)
add_executable(features_bench features_bench.cc)
target_link_libraries(features_bench PRIVATE fuzzygeo_bench_support)
# Issue 13a: the automatic sparse correspondence, tuned and measured in-process.
add_library(fuzzygeo_sparse_eval STATIC sparse_eval.cc)
target_link_libraries(fuzzygeo_sparse_eval PUBLIC fuzzygeo_bench_support fuzzygeo_eval)
add_executable(sparse_tuner sparse_tuner.cc)
target_link_libraries(sparse_tuner PRIVATE fuzzygeo_sparse_eval)
add_executable(ic_bench ic_bench.cc)
target_link_libraries(ic_bench PRIVATE fuzzygeo_bench_support fuzzygeo_eval)
# Our mesh readers against strtod tokenising and OpenMesh's reader of the same bytes.
add_executable(mesh_read_bench mesh_read_bench.cc)
target_link_libraries(mesh_read_bench PRIVATE fuzzygeo_bench_support OpenMeshCore)

if(TARGET fuzzygeo_server)
  add_executable(service_bench service_bench.cc)
  target_link_libraries(service_bench PRIVATE fuzzygeo_bench_support fuzzygeo_server fuzzygeo_client
                        fuzzygeo_eval
                        spdlog::spdlog)
  # Starts the fuzzygeo-server this build made (or loads one given by --address).
  add_executable(load_bench load_bench.cc)
  target_link_libraries(load_bench PRIVATE fuzzygeo_bench_support fuzzygeo_client)
  target_compile_definitions(load_bench PRIVATE
    FUZZYGEO_SERVER_BINARY="$<TARGET_FILE:fuzzygeo-server>")
  add_dependencies(load_bench fuzzygeo-server)
  # Issue 16: cached calls under heavy and abandoned load, slot release after deadlines.
  add_executable(pressure_bench pressure_bench.cc)
  target_link_libraries(pressure_bench PRIVATE fuzzygeo_bench_support fuzzygeo_client)
  target_compile_definitions(pressure_bench PRIVATE
    FUZZYGEO_SERVER_BINARY="$<TARGET_FILE:fuzzygeo-server>")
  add_dependencies(pressure_bench fuzzygeo-server)
  # Issue 13's speed and size tables: MatchShapes end to end against the old route, cold and
  # warm, on the Armadillo pair and its subdivisions (fresh servers this build made).
  add_executable(match_speed_bench match_speed_bench.cc)
  target_link_libraries(match_speed_bench PRIVATE fuzzygeo_bench_support fuzzygeo_client)
  target_compile_definitions(match_speed_bench PRIVATE
    FUZZYGEO_SERVER_BINARY="$<TARGET_FILE:fuzzygeo-server>")
  add_dependencies(match_speed_bench fuzzygeo-server)
endif()

# Issue 7 (beyond the paper): spectral truncation, accuracy against sigma, Theorem 3.2
# measured (OpenMesh's decimater makes the remeshed copy).
add_executable(beyond_bench beyond_bench.cc)
target_link_libraries(beyond_bench PRIVATE fuzzygeo_bench_support fuzzygeo_eval OpenMeshTools
                      OpenMeshCore)

# Issue 13: the default ScoringOptions, chosen by leave-one-category-out cross-validation.
add_executable(defaults_tuner defaults_tuner.cc)
target_link_libraries(defaults_tuner PRIVATE fuzzygeo_bench_support fuzzygeo_eval)

# Issue 13b: the dense map on the SHREC'07 manifests, in process.
add_library(fuzzygeo_dense_eval STATIC dense_eval.cc)
target_link_libraries(fuzzygeo_dense_eval PUBLIC fuzzygeo_bench_support fuzzygeo_eval fuzzygeo_match)
add_executable(dense_bench dense_bench.cc)
target_link_libraries(dense_bench PRIVATE fuzzygeo_dense_eval)
add_executable(dense_size_bench dense_size_bench.cc)
target_link_libraries(dense_size_bench PRIVATE fuzzygeo_bench_support fuzzygeo_eval fuzzygeo_match)

# Issue 14: consistent-hash routing against round robin on a loopback cluster
# (scripts/cluster.sh: PostgreSQL, three replicas, nginx).
if(TARGET fuzzygeo_server)
  add_executable(cluster_bench cluster_bench.cc)
  target_link_libraries(cluster_bench PRIVATE fuzzygeo_client fuzzygeo_server fuzzygeo_core)
  target_compile_definitions(cluster_bench PRIVATE
    FUZZYGEO_SERVER_BINARY="$<TARGET_FILE:fuzzygeo-server>"
    FUZZYGEO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(cluster_bench fuzzygeo-server)
endif()
