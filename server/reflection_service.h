// gRPC server reflection, versions v1 and v1alpha (the same protocol under two package names:
// grpc/reflection/v1/reflection.proto and v1alpha, from Debian's grpc-proto), over the
// generated descriptor pool. gRPC 1.51's reflection plugin serves v1alpha only, and cannot
// resolve the health service (its default health service is not built from a generated
// descriptor), so reflection-only clients could neither find nor call it; this serves both
// versions, and every listed service resolves (server.cc links the health descriptor in).
#ifndef FUZZYGEO_SERVER_REFLECTION_SERVICE_H_
#define FUZZYGEO_SERVER_REFLECTION_SERVICE_H_

#include <grpcpp/impl/codegen/service_type.h>

#include <memory>
#include <string>
#include <vector>

namespace fuzzygeo::server {

// `services` are the full names the server serves (list_services answers them); each must be
// in the generated pool for file_containing_symbol to resolve it.
std::unique_ptr<grpc::Service> MakeReflectionV1(std::vector<std::string> services);
std::unique_ptr<grpc::Service> MakeReflectionV1Alpha(std::vector<std::string> services);

// The names of the two reflection services, for the lists above.
extern const char kReflectionV1[];       // "grpc.reflection.v1.ServerReflection"
extern const char kReflectionV1Alpha[];  // "grpc.reflection.v1alpha.ServerReflection"

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_REFLECTION_SERVICE_H_
