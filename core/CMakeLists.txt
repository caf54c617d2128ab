# fuzzygeo_core: the geometry library. Links no gRPC or protobuf.
add_library(fuzzygeo_core STATIC
  mesh/mesh.cc
  mesh/mesh_data.cc
  mesh/mesh_hash.cc
  mesh/mesh_io.cc
  mesh/mesh_reader_util.cc
  mesh/read_obj.cc
  mesh/read_off.cc
  mesh/read_ply.cc
  mesh/read_stl.cc
  mesh/mesh_topology.cc
  mesh/operators.cc
  mesh/generators.cc
  geodesic/distance_solver.cc
  geodesic/dijkstra.cc
  geodesic/heat_method.cc
  geodesic/spectral_distance.cc
  geodesic/fuzzy_geodesic.cc
  eval/figure5.cc
  eval/manifest.cc
  eval/svg_histogram.cc
  eval/svg_line_chart.cc
  eval/benchmark_error.cc
  eval/correspondence_picture.cc
  io/field_io.cc
  util/file_util.cc
  util/sparse_cholesky.cc
  features/laplace_beltrami.cc
  features/shift_invert_lanczos.cc
  features/heat_kernel_signature.cc
  features/hks_descriptor.cc
  features/persistence.cc
  features/feature_points.cc
  ic/intersection_configuration.cc
  ic/correspondence_scorer.cc
  ic/icd_scorer.cc
  ic/gdd_scorer.cc
  ic/unary_term_scorer.cc
  search/scored_map.cc
  search/leaf_collector.cc
  search/assignment.cc
  search/permutation_ranking.cc
  search/beam_search.cc
  eval/landmarks.cc
)
target_include_directories(fuzzygeo_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_core PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_core
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::span
  PRIVATE OpenSSL::Crypto fuzzygeo_cholmod absl::str_format absl::flat_hash_map
          nlohmann_json::nlohmann_json
          ${CMAKE_DL_LIBS})
target_link_libraries(fuzzygeo_core PRIVATE Spectra::Spectra)
