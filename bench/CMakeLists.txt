add_library(fuzzygeo_bench_support STATIC bench_util.cc)
target_include_directories(fuzzygeo_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzzygeo_bench_support PUBLIC fuzzygeo_core absl::str_format)
target_compile_definitions(fuzzygeo_bench_support PRIVATE
  FUZZYGEO_DEFAULT_DATA_DIR="${FUZZYGEO_DEFAULT_DATA_DIR}")

add_executable(geodesic_bench geodesic_bench.cc)
target_link_libraries(geodesic_bench PRIVATE fuzzygeo_bench_support)

add_executable(ic_bench ic_bench.cc)
target_link_libraries(ic_bench PRIVATE fuzzygeo_bench_support)
