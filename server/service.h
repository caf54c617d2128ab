// The gRPC transport: each RPC converts the call to a RequestHandler call, maps the status in
// one place (grpc_status.h) and logs one line (method, mesh ids, duration, status).
#ifndef FUZZYGEO_SERVER_SERVICE_H_
#define FUZZYGEO_SERVER_SERVICE_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <thread>

#include "fuzzygeo/v1/service.grpc.pb.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {

// Cancels calls still running some time after their deadline (grpc::ServerContext::TryCancel):
// the backstop for what checks no StopCondition, chiefly an upload whose client stops sending
// chunks, which would otherwise hold a server thread for ever. One thread for all calls.
class CallWatchdog {
 public:
  CallWatchdog();
  ~CallWatchdog();

  // Watches `ctx` until the Watch is destroyed (before the call returns).
  class Watch {
   public:
    Watch(CallWatchdog* dog, uint64_t id) : dog_(dog), id_(id) {}
    Watch(const Watch&) = delete;
    ~Watch() { dog_->Remove(id_); }

   private:
    CallWatchdog* dog_;
    uint64_t id_;
  };
  Watch Add(grpc::ServerContext* ctx, std::chrono::steady_clock::time_point cancel_at);
  int64_t cancelled() const;  // calls cancelled so far

 private:
  void Remove(uint64_t id);
  void Run();

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<uint64_t, std::pair<std::chrono::steady_clock::time_point, grpc::ServerContext*>>
      calls_;  // guarded by mu_
  uint64_t next_id_ = 0;    // guarded by mu_
  int64_t cancelled_ = 0;   // guarded by mu_
  bool stopping_ = false;   // guarded by mu_
  std::thread thread_;
};

class FuzzyGeoService final : public v1::FuzzyGeo::Service {
 public:
  // `default_time_limit` applies to requests that carry no deadline.
  FuzzyGeoService(RequestHandler* handler, std::chrono::milliseconds default_time_limit)
      : handler_(handler), default_time_limit_(default_time_limit) {}

  // Drain (SIGTERM): from BeginDrain on, new calls are refused with UNAVAILABLE; calls in
  // flight go on until CancelInFlight, which makes every one of them stop at its next check
  // (CANCELLED, "the server is shutting down"). WaitIdle waits until none is in flight or the
  // deadline passes; true if none is.
  void BeginDrain() {
    std::lock_guard<std::mutex> lock(in_flight_mu_);
    draining_ = true;
  }
  void CancelInFlight() { shutting_down_ = true; }
  bool WaitIdle(std::chrono::steady_clock::time_point deadline);
  int64_t in_flight() const;

  grpc::Status UploadMesh(grpc::ServerContext* ctx,
                          grpc::ServerReader<v1::UploadMeshRequest>* reader,
                          v1::UploadMeshResponse* response) override;
  grpc::Status GetMesh(grpc::ServerContext* ctx, const v1::GetMeshRequest* request,
                       v1::GetMeshResponse* response) override;
  grpc::Status GetMeshGeometry(grpc::ServerContext* ctx, const v1::GetMeshGeometryRequest* request,
                               grpc::ServerWriter<v1::GetMeshGeometryResponse>* writer) override;
  grpc::Status ListMeshes(grpc::ServerContext* ctx, const v1::ListMeshesRequest* request,
                          v1::ListMeshesResponse* response) override;
  grpc::Status DeleteMesh(grpc::ServerContext* ctx, const v1::DeleteMeshRequest* request,
                          v1::DeleteMeshResponse* response) override;
  grpc::Status DetectFeatures(grpc::ServerContext* ctx, const v1::DetectFeaturesRequest* request,
                              grpc::ServerWriter<v1::DetectFeaturesResponse>* writer) override;
  grpc::Status MatchShapes(grpc::ServerContext* ctx, const v1::MatchShapesRequest* request,
                           grpc::ServerWriter<v1::MatchShapesResponse>* writer) override;
  grpc::Status GetDistanceFields(grpc::ServerContext* ctx,
                                 const v1::GetDistanceFieldsRequest* request,
                                 grpc::ServerWriter<v1::GetDistanceFieldsResponse>* writer) override;
  grpc::Status GetFuzzyGeodesic(grpc::ServerContext* ctx,
                                const v1::GetFuzzyGeodesicRequest* request,
                                grpc::ServerWriter<v1::GetFuzzyGeodesicResponse>* writer) override;
  grpc::Status GetIntersectionConfiguration(
      grpc::ServerContext* ctx, const v1::GetIntersectionConfigurationRequest* request,
      grpc::ServerWriter<v1::GetIntersectionConfigurationResponse>* writer) override;
  grpc::Status RankPermutations(grpc::ServerContext* ctx,
                                const v1::RankPermutationsRequest* request,
                                v1::RankPermutationsResponse* response) override;
  grpc::Status BeamSearch(grpc::ServerContext* ctx, const v1::BeamSearchRequest* request,
                          v1::BeamSearchResponse* response) override;
  grpc::Status GetServerStats(grpc::ServerContext* ctx, const v1::GetServerStatsRequest* request,
                              v1::GetServerStatsResponse* response) override;

 private:
  // The client's deadline or the server's time limit, whichever comes first (named in the
  // DEADLINE_EXCEEDED message), and the call's cancellation, for core's searches.
  StopCondition StopFor(grpc::ServerContext* ctx) const;
  // The watchdog's time for a call: its deadline plus a second, so that a computation that
  // checks its StopCondition answers DEADLINE_EXCEEDED itself first.
  CallWatchdog::Watch Watch(grpc::ServerContext* ctx);

  // Counts a call in flight for the drain, or refuses it (UNAVAILABLE) once draining.
  class InFlight {
   public:
    explicit InFlight(FuzzyGeoService* service);
    ~InFlight();
    InFlight(const InFlight&) = delete;
    const absl::Status& refused() const { return refused_; }

   private:
    FuzzyGeoService* service_;
    absl::Status refused_;
  };

  RequestHandler* handler_;
  std::chrono::milliseconds default_time_limit_;
  CallWatchdog watchdog_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> shutting_down_{false};  // the stop conditions' cancel flag
  mutable std::mutex in_flight_mu_;
  std::condition_variable idle_cv_;
  int64_t in_flight_ = 0;  // guarded by in_flight_mu_
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_SERVICE_H_
