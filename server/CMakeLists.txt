# fuzzygeo_server: the store, the cache, the request handler and the gRPC transport.
# libpq (Debian libpq-dev) for the PostgreSQL mesh store, used by postgres_mesh_store.cc only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET GLOBAL libpq)  # the tests use it too

add_library(fuzzygeo_server STATIC
  derived_cache.cc
  mesh_store.cc
  postgres_mesh_store.cc
  request_handler.cc
  server.cc
  service.cc
)
target_include_directories(fuzzygeo_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_server PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_server
  PUBLIC fuzzygeo_core fuzzygeo_proto absl::flat_hash_map absl::statusor
  PRIVATE gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog absl::str_format PkgConfig::LIBPQ
          OpenSSL::Crypto)

add_executable(fuzzygeo-server main.cc)
target_link_libraries(fuzzygeo-server PRIVATE fuzzygeo_server CLI11::CLI11 spdlog::spdlog)
