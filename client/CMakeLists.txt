# fuzzygeo_client: a client library over the service, and the `fuzzygeo` CLI.
add_library(fuzzygeo_client STATIC client.cc commands.cc eval.cc mesh_id_cache.cc)
target_include_directories(fuzzygeo_client PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_client PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_client PUBLIC fuzzygeo_core fuzzygeo_eval fuzzygeo_proto fuzzygeo_proto_options gRPC::grpc++
                      PRIVATE absl::str_format)

add_executable(fuzzygeo main.cc)
target_link_libraries(fuzzygeo PRIVATE fuzzygeo_client CLI11::CLI11)
add_subdirectory(python)
