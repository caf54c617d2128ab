// The gRPC transport: each RPC converts the call to a RequestHandler call, maps the status in
// one place (grpc_status.h) and logs one line (method, mesh ids, duration, status).
#ifndef FUZZYGEO_SERVER_SERVICE_H_
#define FUZZYGEO_SERVER_SERVICE_H_

#include <chrono>

#include "fuzzygeo/v1/service.grpc.pb.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {

class FuzzyGeoService final : public v1::FuzzyGeo::Service {
 public:
  // `default_time_limit` applies to requests that carry no deadline.
  FuzzyGeoService(RequestHandler* handler, std::chrono::milliseconds default_time_limit)
      : handler_(handler), default_time_limit_(default_time_limit) {}

  grpc::Status UploadMesh(grpc::ServerContext* ctx,
                          grpc::ServerReader<v1::UploadMeshRequest>* reader,
                          v1::UploadMeshResponse* response) override;
  grpc::Status GetMesh(grpc::ServerContext* ctx, const v1::GetMeshRequest* request,
                       v1::GetMeshResponse* response) override;
  grpc::Status ListMeshes(grpc::ServerContext* ctx, const v1::ListMeshesRequest* request,
                          v1::ListMeshesResponse* response) override;
  grpc::Status DeleteMesh(grpc::ServerContext* ctx, const v1::DeleteMeshRequest* request,
                          v1::DeleteMeshResponse* response) override;
  grpc::Status DetectFeatures(grpc::ServerContext* ctx, const v1::DetectFeaturesRequest* request,
                              v1::DetectFeaturesResponse* response) override;
  grpc::Status GetDistanceFields(grpc::ServerContext* ctx,
                                 const v1::GetDistanceFieldsRequest* request,
                                 grpc::ServerWriter<v1::DistanceField>* writer) override;
  grpc::Status GetFuzzyGeodesic(grpc::ServerContext* ctx,
                                const v1::GetFuzzyGeodesicRequest* request,
                                v1::GetFuzzyGeodesicResponse* response) override;
  grpc::Status GetIntersectionConfiguration(
      grpc::ServerContext* ctx, const v1::GetIntersectionConfigurationRequest* request,
      v1::GetIntersectionConfigurationResponse* response) override;
  grpc::Status RankPermutations(grpc::ServerContext* ctx,
                                const v1::RankPermutationsRequest* request,
                                v1::RankPermutationsResponse* response) override;
  grpc::Status BeamSearch(grpc::ServerContext* ctx, const v1::BeamSearchRequest* request,
                          v1::BeamSearchResponse* response) override;
  grpc::Status GetServerStats(grpc::ServerContext* ctx, const v1::GetServerStatsRequest* request,
                              v1::GetServerStatsResponse* response) override;

 private:
  // The client's deadline (or the default limit) and its cancellation, for core's searches.
  StopCondition StopFor(grpc::ServerContext* ctx) const;

  RequestHandler* handler_;
  std::chrono::milliseconds default_time_limit_;
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_SERVICE_H_
