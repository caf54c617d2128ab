# The geometry library, one static target per floor. A floor may use only the floors below it;
# the link checks in tests/layering (and tests/layering/check_includes.sh) enforce it:
#
#   fuzzygeo_match      match/     matching two shapes (issue 13): the automatic sparse
#                                  correspondence and the dense map, its proxy path
#   fuzzygeo_pipeline   pipeline/  the scoring pipeline: options, derived data, scorer factory
#   fuzzygeo_search     search/    permutation ranking, beam search             (Section 5)
#   fuzzygeo_ic         ic/        intersection configuration, ICD, GDD         (Section 4)
#   fuzzygeo_features   features/  HKS, HKS descriptor, persistent maxima       (Section 5)
#   fuzzygeo_geodesic   geodesic/  distance solvers, fuzzy geodesics            (Section 3)
#   fuzzygeo_spectral   spectral/  Laplace-Beltrami spectrum
#   fuzzygeo_io         io/        per-vertex fields and pictures as files
#   fuzzygeo_mesh       mesh/      mesh type, reading and writing, hash, topology, operators
#   fuzzygeo_util       util/      files, sparse Cholesky, stop conditions
#
# fuzzygeo_eval (eval/: benchmark manifests, landmarks, statistics, reports) sits beside the
# service, above the pipeline: the server does not link it. None links gRPC or protobuf.
set(FUZZYGEO_CORE_FLOORS util mesh io spectral geodesic features ic search pipeline match)
set(FUZZYGEO_CORE_FLOORS ${FUZZYGEO_CORE_FLOORS} PARENT_SCOPE)  # for tests/layering

function(fuzzygeo_floor name)
  cmake_parse_arguments(F "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(fuzzygeo_${name} STATIC ${F_SOURCES})
  target_include_directories(fuzzygeo_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(fuzzygeo_${name} PRIVATE ${FUZZYGEO_WARNINGS})
  target_link_libraries(fuzzygeo_${name} PUBLIC ${F_PUBLIC} PRIVATE ${F_PRIVATE})
endfunction()

fuzzygeo_floor(util
  SOURCES util/file_util.cc util/parallel_for.cc util/sparse_cholesky.cc
    util/sparse_ldlt_pivots.cc
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::span
  PRIVATE fuzzygeo_cholmod absl::str_format)
fuzzygeo_floor(mesh
  SOURCES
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
    mesh/raw_mesh.cc
    mesh/operators.cc
    mesh/generators.cc
  PUBLIC fuzzygeo_util
  PRIVATE OpenSSL::Crypto absl::str_format absl::flat_hash_map ${CMAKE_DL_LIBS})
fuzzygeo_floor(io
  SOURCES io/field_io.cc io/vertex_painting.cc io/correspondence_picture.cc
    io/correspondence_page.cc
  PUBLIC fuzzygeo_mesh
  PRIVATE absl::str_format)
fuzzygeo_floor(spectral
  SOURCES spectral/laplace_beltrami.cc spectral/shift_invert_lanczos.cc
  PUBLIC fuzzygeo_mesh
  PRIVATE Spectra::Spectra absl::str_format)
fuzzygeo_floor(geodesic
  SOURCES
    geodesic/distance_solver.cc
    geodesic/dijkstra.cc
    geodesic/heat_method.cc
    geodesic/intrinsic_delaunay.cc
    geodesic/spectral_distance.cc
    geodesic/fuzzy_geodesic.cc
  PUBLIC fuzzygeo_spectral
  PRIVATE absl::str_format)
fuzzygeo_floor(features
  SOURCES
    features/heat_kernel_signature.cc
    features/hks_descriptor.cc
    features/persistence.cc
    features/feature_points.cc
  PUBLIC fuzzygeo_geodesic fuzzygeo_io
  PRIVATE absl::str_format)
fuzzygeo_floor(ic
  SOURCES
    ic/intersection_configuration.cc
    ic/correspondence_scorer.cc
    ic/icd_scorer.cc
    ic/gdd_scorer.cc
    ic/unary_term_scorer.cc
  PUBLIC fuzzygeo_geodesic
  PRIVATE absl::str_format)
fuzzygeo_floor(search
  SOURCES
    search/scored_map.cc
    search/leaf_collector.cc
    search/assignment.cc
    search/permutation_ranking.cc
    search/beam_search.cc
  PUBLIC fuzzygeo_ic)
fuzzygeo_floor(pipeline
  SOURCES pipeline/scoring_options.cc pipeline/derived_data.cc pipeline/scorer_factory.cc
  PUBLIC fuzzygeo_features fuzzygeo_ic fuzzygeo_search absl::function_ref
  PRIVATE absl::str_format)

fuzzygeo_floor(match
  SOURCES
    match/sparse_features.cc
    match/sparse_correspondence.cc
    match/sparse_proxy.cc
    match/sparse_orientation.cc
    match/sparse_verification.cc
    match/dense_sampling.cc
    match/dense_nearest.cc
    match/dense_map.cc
    match/dense_orientation.cc
    match/dense_proxy.cc
    match/dense_picture.cc
    match/dense_match.cc
    match/dense_distortion.cc
  PUBLIC fuzzygeo_pipeline
  PRIVATE OpenMeshTools OpenMeshCore absl::str_format absl::flat_hash_map absl::flat_hash_set)

# Everything below the service, for code that uses the whole library (server, client, tests).
add_library(fuzzygeo_core INTERFACE)
target_link_libraries(fuzzygeo_core INTERFACE fuzzygeo_match)

# Evaluation: benchmark manifests, ground truth, statistics, charts (not linked by the server).
add_library(fuzzygeo_eval STATIC
  eval/figure5.cc
  eval/manifest.cc
  eval/svg_histogram.cc
  eval/svg_line_chart.cc
  eval/benchmark_error.cc
  eval/landmarks.cc
  eval/feature_detection.cc
  eval/dense_benchmark.cc
  eval/manifest_eval.cc
  eval/in_process_backend.cc
  eval/report_viewer.cc
)
target_include_directories(fuzzygeo_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_eval PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_eval PUBLIC fuzzygeo_core
                      PRIVATE nlohmann_json::nlohmann_json absl::str_format)
