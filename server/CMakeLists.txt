# fuzzygeo_proto_options: the wire's option messages <-> core's option structs (the server and
# the CLI both convert through it).
add_library(fuzzygeo_proto_options STATIC proto_options.cc)
target_include_directories(fuzzygeo_proto_options PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_proto_options PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_proto_options PUBLIC fuzzygeo_core fuzzygeo_proto)

# libpq (Debian libpq-dev) for the PostgreSQL mesh store (postgres_*.cc only).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET GLOBAL libpq)  # the tests use it too

# fuzzygeo_server: the store, the cache, the request handlers and the gRPC transport.
add_library(fuzzygeo_server STATIC
  cached_pipeline.cc
  compute_gate.cc
  derived_cache.cc
  array_chunks.cc
  field_handlers.cc
  limits.cc
  mesh_handlers.cc
  mesh_store.cc
  postgres_connection.cc
  postgres_mesh_store.cc
  search_handlers.cc
  server.cc
  service.cc
)
target_include_directories(fuzzygeo_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_server PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_server
  PUBLIC fuzzygeo_core fuzzygeo_proto fuzzygeo_proto_options absl::flat_hash_map absl::statusor
  PRIVATE gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog absl::str_format PkgConfig::LIBPQ
          OpenSSL::Crypto)

add_executable(fuzzygeo-server main.cc)
target_link_libraries(fuzzygeo-server PRIVATE fuzzygeo_server CLI11::CLI11 spdlog::spdlog)
