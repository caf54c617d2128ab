#include "server/service.h"

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "server/grpc_status.h"

namespace fuzzygeo::server {
namespace {

// One log line per request: method, mesh ids, duration, status.
class RequestLog {
 public:
  RequestLog(RequestHandler* handler, const char* method, std::string meshes)
      : method_(method), meshes_(std::move(meshes)), start_(std::chrono::steady_clock::now()) {
    handler->NoteRequest();
  }
  void set_meshes(std::string meshes) { meshes_ = std::move(meshes); }
  grpc::Status Finish(const absl::Status& status) {
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
            .count();
    if (status.ok()) {
      spdlog::info("{} mesh={} {:.1f} ms OK", method_, meshes_, ms);
    } else {
      spdlog::log(status.code() == absl::StatusCode::kInternal ||
                          status.code() == absl::StatusCode::kDataLoss
                      ? spdlog::level::err
                      : spdlog::level::info,
                  "{} mesh={} {:.1f} ms {}: {}", method_, meshes_, ms,
                  absl::StatusCodeToString(status.code()), std::string(status.message()));
    }
    return ToGrpcStatus(status);
  }

 private:
  const char* method_;
  std::string meshes_;
  std::chrono::steady_clock::time_point start_;
};

std::string Short(const std::string& id) { return id.size() > 12 ? id.substr(0, 12) : id; }

// A streaming handler's emit: each message to the client, or CANCELLED if it went away.
template <typename Response>
Emit<Response> WriteTo(grpc::ServerWriter<Response>* writer) {
  return [writer](const Response& message) {
    return writer->Write(message) ? absl::OkStatus()
                                  : absl::CancelledError("the client stopped reading");
  };
}

template <typename Response>
absl::Status Assign(absl::StatusOr<Response> result, Response* out) {
  if (!result.ok()) return result.status();
  *out = *std::move(result);
  return absl::OkStatus();
}

}  // namespace

CallWatchdog::CallWatchdog() : thread_([this] { Run(); }) {}

CallWatchdog::~CallWatchdog() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

CallWatchdog::Watch CallWatchdog::Add(grpc::ServerContext* ctx,
                                      std::chrono::steady_clock::time_point cancel_at) {
  std::lock_guard<std::mutex> lock(mu_);
  const uint64_t id = next_id_++;
  calls_.emplace(id, std::make_pair(cancel_at, ctx));
  cv_.notify_all();
  return Watch(this, id);
}

void CallWatchdog::Remove(uint64_t id) {
  std::lock_guard<std::mutex> lock(mu_);
  calls_.erase(id);
}

int64_t CallWatchdog::cancelled() const {
  std::lock_guard<std::mutex> lock(mu_);
  return cancelled_;
}

void CallWatchdog::Run() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    const auto now = std::chrono::steady_clock::now();
    auto next = now + std::chrono::hours(1);
    for (auto it = calls_.begin(); it != calls_.end();) {
      if (it->second.first <= now) {
        // Under mu_: the call cannot return (and free its context) meanwhile.
        it->second.second->TryCancel();
        ++cancelled_;
        spdlog::warn("cancelled a call still running past its time limit");
        it = calls_.erase(it);
      } else {
        next = std::min(next, it->second.first);
        ++it;
      }
    }
    cv_.wait_until(lock, next);
  }
}

StopCondition FuzzyGeoService::StopFor(grpc::ServerContext* ctx) const {
  StopCondition stop;
  const auto now_system = std::chrono::system_clock::now();
  const auto now_steady = std::chrono::steady_clock::now();
  auto deadline = now_steady + default_time_limit_;
  std::string what = absl::StrCat("the server's time limit of ", default_time_limit_.count() / 1e3,
                                  " s per request (--request-time-limit)");
  const auto client = ctx->deadline();
  if (client != std::chrono::system_clock::time_point::max()) {
    const auto client_steady =
        now_steady + std::chrono::duration_cast<std::chrono::nanoseconds>(client - now_system);
    if (client_steady < deadline) {
      deadline = client_steady;
      what = "the client's deadline";
    }
  }
  stop.set_deadline(deadline, std::move(what));
  stop.set_cancel_callback([ctx] { return ctx->IsCancelled(); },
                           "the call was cancelled (by the client, or its connection closed)");
  stop.set_cancel_flag(&shutting_down_,
                       "the server is shutting down (SIGTERM) and its grace period ended");
  return stop;
}

FuzzyGeoService::InFlight::InFlight(FuzzyGeoService* service) : service_(service) {
  std::lock_guard<std::mutex> lock(service_->in_flight_mu_);
  if (service_->draining_) {
    refused_ = absl::UnavailableError(
        "the server is shutting down (SIGTERM) and takes no new calls; retry on another replica "
        "or after it restarts");
    service_ = nullptr;
    return;
  }
  ++service_->in_flight_;
}

FuzzyGeoService::InFlight::~InFlight() {
  if (service_ == nullptr) return;
  {
    std::lock_guard<std::mutex> lock(service_->in_flight_mu_);
    --service_->in_flight_;
  }
  service_->idle_cv_.notify_all();
}

bool FuzzyGeoService::WaitIdle(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(in_flight_mu_);
  return idle_cv_.wait_until(lock, deadline, [&] { return in_flight_ == 0; });
}

int64_t FuzzyGeoService::in_flight() const {
  std::lock_guard<std::mutex> lock(in_flight_mu_);
  return in_flight_;
}

CallWatchdog::Watch FuzzyGeoService::Watch(grpc::ServerContext* ctx) {
  auto cancel_at = std::chrono::steady_clock::now() + default_time_limit_;
  const auto client = ctx->deadline();
  if (client != std::chrono::system_clock::time_point::max()) {
    cancel_at = std::min(cancel_at, std::chrono::steady_clock::now() +
                                        std::chrono::duration_cast<std::chrono::nanoseconds>(
                                            client - std::chrono::system_clock::now()));
  }
  return watchdog_.Add(ctx, cancel_at + std::chrono::seconds(1));
}

grpc::Status FuzzyGeoService::UploadMesh(grpc::ServerContext* ctx,
                                         grpc::ServerReader<v1::UploadMeshRequest>* reader,
                                         v1::UploadMeshResponse* response) {
  RequestLog log(handler_, "UploadMesh", "-");
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  v1::UploadMeshRequest part;
  if (!reader->Read(&part) || part.part_case() != v1::UploadMeshRequest::kHeader) {
    return log.Finish(absl::InvalidArgumentError(
        "the first UploadMeshRequest must carry the header (format, name)"));
  }
  const v1::UploadHeader header = part.header();
  const int64_t limit = handler_->limits().max_mesh_bytes;
  if (static_cast<int64_t>(header.total_bytes()) > limit) {
    return log.Finish(absl::ResourceExhaustedError(
        absl::StrCat("header.total_bytes = ", header.total_bytes(),
                     ": the server accepts meshes of at most ", limit, " bytes (--max-mesh-bytes)")));
  }
  std::string bytes;
  if (header.total_bytes() > 0) bytes.reserve(header.total_bytes());
  while (reader->Read(&part)) {
    if (part.part_case() != v1::UploadMeshRequest::kChunk) {
      return log.Finish(
          absl::InvalidArgumentError("UploadMeshRequest: only the first message may be a header"));
    }
    if (static_cast<int64_t>(bytes.size() + part.chunk().size()) > limit) {
      return log.Finish(absl::ResourceExhaustedError(absl::StrCat(
          "the upload exceeds ", limit, " bytes, the largest mesh the server accepts "
          "(--max-mesh-bytes)")));
    }
    bytes += part.chunk();
  }
  if (header.total_bytes() > 0 && bytes.size() != header.total_bytes() && !ctx->IsCancelled()) {
    return log.Finish(absl::InvalidArgumentError(
        absl::StrCat("header.total_bytes = ", header.total_bytes(), " but ", bytes.size(),
                     " bytes arrived: the upload is incomplete or the header is wrong")));
  }
  if (ctx->IsCancelled()) {
    return log.Finish(absl::CancelledError(absl::StrCat(
        "the upload was cancelled: by the client, or because it took longer than the server's "
        "time limit of ", default_time_limit_.count() / 1e3, " s per request "
        "(--request-time-limit)")));
  }
  absl::StatusOr<v1::UploadMeshResponse> result = handler_->UploadMesh(header, bytes, StopFor(ctx));
  if (result.ok()) log.set_meshes(Short(result->mesh().mesh_id()));
  return log.Finish(Assign(std::move(result), response));
}

grpc::Status FuzzyGeoService::GetMesh(grpc::ServerContext*, const v1::GetMeshRequest* request,
                                      v1::GetMeshResponse* response) {
  RequestLog log(handler_, "GetMesh", Short(request->mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  return log.Finish(Assign(handler_->GetMesh(*request), response));
}

grpc::Status FuzzyGeoService::GetMeshGeometry(
    grpc::ServerContext* ctx, const v1::GetMeshGeometryRequest* request,
    grpc::ServerWriter<v1::GetMeshGeometryResponse>* writer) {
  RequestLog log(handler_, "GetMeshGeometry", Short(request->mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(handler_->GetMeshGeometry(*request, StopFor(ctx), WriteTo(writer)));
}

grpc::Status FuzzyGeoService::ListMeshes(grpc::ServerContext*, const v1::ListMeshesRequest* request,
                                         v1::ListMeshesResponse* response) {
  RequestLog log(handler_, "ListMeshes", "-");
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  return log.Finish(Assign(handler_->ListMeshes(*request), response));
}

grpc::Status FuzzyGeoService::DeleteMesh(grpc::ServerContext*, const v1::DeleteMeshRequest* request,
                                         v1::DeleteMeshResponse* response) {
  RequestLog log(handler_, "DeleteMesh", Short(request->mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  return log.Finish(Assign(handler_->DeleteMesh(*request), response));
}

grpc::Status FuzzyGeoService::DetectFeatures(grpc::ServerContext* ctx,
                                             const v1::DetectFeaturesRequest* request,
                                             grpc::ServerWriter<v1::DetectFeaturesResponse>* writer) {
  RequestLog log(handler_, "DetectFeatures", Short(request->mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(handler_->DetectFeatures(*request, StopFor(ctx), WriteTo(writer)));
}

grpc::Status FuzzyGeoService::MatchShapes(grpc::ServerContext* ctx,
                                          const v1::MatchShapesRequest* request,
                                          grpc::ServerWriter<v1::MatchShapesResponse>* writer) {
  RequestLog log(handler_, "MatchShapes",
                 absl::StrCat(Short(request->source_mesh_id()), " -> ",
                              Short(request->target_mesh_id())));
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(handler_->MatchShapes(*request, StopFor(ctx), WriteTo(writer)));
}

grpc::Status FuzzyGeoService::GetDistanceFields(
    grpc::ServerContext* ctx, const v1::GetDistanceFieldsRequest* request,
    grpc::ServerWriter<v1::GetDistanceFieldsResponse>* writer) {
  RequestLog log(handler_, "GetDistanceFields", Short(request->mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(handler_->GetDistanceFields(*request, StopFor(ctx), WriteTo(writer)));
}

grpc::Status FuzzyGeoService::GetFuzzyGeodesic(
    grpc::ServerContext* ctx, const v1::GetFuzzyGeodesicRequest* request,
    grpc::ServerWriter<v1::GetFuzzyGeodesicResponse>* writer) {
  RequestLog log(handler_, "GetFuzzyGeodesic", Short(request->mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(handler_->GetFuzzyGeodesic(*request, StopFor(ctx), WriteTo(writer)));
}

grpc::Status FuzzyGeoService::GetIntersectionConfiguration(
    grpc::ServerContext* ctx, const v1::GetIntersectionConfigurationRequest* request,
    grpc::ServerWriter<v1::GetIntersectionConfigurationResponse>* writer) {
  RequestLog log(handler_, "GetIntersectionConfiguration", Short(request->mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(
      handler_->GetIntersectionConfiguration(*request, StopFor(ctx), WriteTo(writer)));
}

grpc::Status FuzzyGeoService::RankPermutations(grpc::ServerContext* ctx,
                                               const v1::RankPermutationsRequest* request,
                                               v1::RankPermutationsResponse* response) {
  RequestLog log(handler_, "RankPermutations",
                 Short(request->source().mesh_id()) + "," + Short(request->target().mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(Assign(handler_->RankPermutations(*request, StopFor(ctx)), response));
}

grpc::Status FuzzyGeoService::BeamSearch(grpc::ServerContext* ctx,
                                         const v1::BeamSearchRequest* request,
                                         v1::BeamSearchResponse* response) {
  RequestLog log(handler_, "BeamSearch",
                 Short(request->source().mesh_id()) + "," + Short(request->target().mesh_id()));
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  const CallWatchdog::Watch watch = Watch(ctx);
  return log.Finish(Assign(handler_->BeamSearch(*request, StopFor(ctx)), response));
}

grpc::Status FuzzyGeoService::GetServerStats(grpc::ServerContext*,
                                             const v1::GetServerStatsRequest* request,
                                             v1::GetServerStatsResponse* response) {
  RequestLog log(handler_, "GetServerStats", "-");
  const InFlight call(this);
  if (!call.refused().ok()) return log.Finish(call.refused());
  return log.Finish(Assign(handler_->GetServerStats(*request), response));
}

}  // namespace fuzzygeo::server
