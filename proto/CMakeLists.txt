# fuzzygeo_proto: the generated protobuf and gRPC code of proto/fuzzygeo/v1, its own target.
add_library(fuzzygeo_proto STATIC fuzzygeo/v1/service.proto fuzzygeo/health/v1/health.proto)
target_link_libraries(fuzzygeo_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(fuzzygeo_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET fuzzygeo_proto LANGUAGE cpp)
protobuf_generate(TARGET fuzzygeo_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>")
