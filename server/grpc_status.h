// The one place where absl::Status becomes grpc::Status. The two share numeric codes, so the
// mapping keeps the code and the message as they are.
#ifndef FUZZYGEO_SERVER_GRPC_STATUS_H_
#define FUZZYGEO_SERVER_GRPC_STATUS_H_

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace fuzzygeo::server {

inline grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), std::string(status.message()));
}

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_GRPC_STATUS_H_
