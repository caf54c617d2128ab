# fuzzygeo_proto_options: the wire's option messages <-> core's option structs (the server and
# the CLI both convert through it).
add_library(fuzzygeo_proto_options STATIC proto_options.cc)
target_include_directories(fuzzygeo_proto_options PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_proto_options PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_proto_options PUBLIC fuzzygeo_core fuzzygeo_proto)

# grpc.reflection v1 and v1alpha, generated from Debian's grpc-proto (gRPC 1.51's reflection
# plugin serves v1alpha only, and its library would register v1alpha's descriptors a second
# time, so the server serves both itself: reflection_service.h).
find_path(FUZZYGEO_GRPC_PROTO_DIR grpc/reflection/v1/reflection.proto
  PATHS /usr/share/grpc-proto /usr/local/share/grpc-proto REQUIRED
  DOC "root of the gRPC .proto files (Debian package grpc-proto)")
# (CMake 3.25's protobuf_generate places outputs relative to the source folder, which fails
# for protos outside it, hence the plain command.)
set(FUZZYGEO_REFLECTION_OUT ${CMAKE_CURRENT_BINARY_DIR}/reflection)
set(FUZZYGEO_REFLECTION_SOURCES)
foreach(version v1 v1alpha)
  set(proto grpc/reflection/${version}/reflection.proto)
  set(base ${FUZZYGEO_REFLECTION_OUT}/grpc/reflection/${version}/reflection)
  add_custom_command(
    OUTPUT ${base}.pb.h ${base}.pb.cc ${base}.grpc.pb.h ${base}.grpc.pb.cc
    COMMAND ${CMAKE_COMMAND} -E make_directory ${FUZZYGEO_REFLECTION_OUT}
    COMMAND protobuf::protoc --cpp_out ${FUZZYGEO_REFLECTION_OUT}
            --grpc_out ${FUZZYGEO_REFLECTION_OUT}
            --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
            -I ${FUZZYGEO_GRPC_PROTO_DIR} ${FUZZYGEO_GRPC_PROTO_DIR}/${proto}
    DEPENDS ${FUZZYGEO_GRPC_PROTO_DIR}/${proto} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "Generating the reflection ${version} service"
    VERBATIM)
  list(APPEND FUZZYGEO_REFLECTION_SOURCES ${base}.pb.cc ${base}.grpc.pb.cc)
endforeach()
add_library(fuzzygeo_reflection_proto STATIC ${FUZZYGEO_REFLECTION_SOURCES})
target_link_libraries(fuzzygeo_reflection_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(fuzzygeo_reflection_proto PUBLIC ${FUZZYGEO_REFLECTION_OUT})

# libpq (Debian libpq-dev) for the PostgreSQL mesh store (postgres_*.cc only).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET GLOBAL libpq)  # the tests use it too

# fuzzygeo_server: the store, the cache, the request handlers and the gRPC transport.
add_library(fuzzygeo_server STATIC
  access.cc
  cached_pipeline.cc
  compute_gate.cc
  derived_cache.cc
  array_chunks.cc
  field_handlers.cc
  limits.cc
  mesh_handlers.cc
  process_memory.cc
  mesh_store.cc
  postgres_connection.cc
  postgres_mesh_store.cc
  reflection_service.cc
  search_handlers.cc
  match_handlers.cc
  server.cc
  service.cc
)
target_include_directories(fuzzygeo_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(fuzzygeo_server PRIVATE ${FUZZYGEO_WARNINGS})
target_link_libraries(fuzzygeo_server
  PUBLIC fuzzygeo_core fuzzygeo_proto fuzzygeo_proto_options absl::flat_hash_map absl::statusor
  PRIVATE gRPC::grpc++ fuzzygeo_reflection_proto spdlog::spdlog absl::str_format PkgConfig::LIBPQ
          OpenSSL::Crypto)

add_executable(fuzzygeo-server main.cc)
target_link_libraries(fuzzygeo-server PRIVATE fuzzygeo_server CLI11::CLI11 spdlog::spdlog)
