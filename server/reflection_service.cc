#include "server/reflection_service.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <set>
#include <utility>

#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"

namespace fuzzygeo::server {

const char kReflectionV1[] = "grpc.reflection.v1.ServerReflection";
const char kReflectionV1Alpha[] = "grpc.reflection.v1alpha.ServerReflection";

namespace {

namespace pb = ::google::protobuf;

// One implementation for both versions: `V` is the generated namespace's message set.
template <typename Service, typename Request, typename Response>
class ReflectionService final : public Service {
 public:
  explicit ReflectionService(std::vector<std::string> services)
      : services_(std::move(services)) {
    std::sort(services_.begin(), services_.end());
  }

  grpc::Status ServerReflectionInfo(
      grpc::ServerContext* ctx, grpc::ServerReaderWriter<Response, Request>* stream) override {
    // Files already sent on this stream: a client builds its pool incrementally, so each
    // file (and dependency) is sent once.
    std::set<std::string> sent;
    Request request;
    while (stream->Read(&request)) {
      Response response;
      response.set_valid_host(request.host());
      *response.mutable_original_request() = request;
      Answer(request, &sent, &response);
      if (!stream->Write(response)) break;
    }
    return ctx->IsCancelled() ? grpc::Status::CANCELLED : grpc::Status::OK;
  }

 private:
  void Answer(const Request& request, std::set<std::string>* sent, Response* response) const {
    const pb::DescriptorPool* pool = pb::DescriptorPool::generated_pool();
    switch (request.message_request_case()) {
      case Request::kListServices:
        for (const std::string& name : services_) {
          response->mutable_list_services_response()->add_service()->set_name(name);
        }
        return;
      case Request::kFileByFilename:
        return SendFile(pool->FindFileByName(request.file_by_filename()), "file",
                        request.file_by_filename(), sent, response);
      case Request::kFileContainingSymbol:
        return SendFile(pool->FindFileContainingSymbol(request.file_containing_symbol()),
                        "symbol", request.file_containing_symbol(), sent, response);
      case Request::kFileContainingExtension: {
        const auto& e = request.file_containing_extension();
        const pb::Descriptor* type = pool->FindMessageTypeByName(e.containing_type());
        const pb::FieldDescriptor* ext =
            type == nullptr ? nullptr : pool->FindExtensionByNumber(type, e.extension_number());
        return SendFile(ext == nullptr ? nullptr : ext->file(), "extension",
                        e.containing_type() + " " + std::to_string(e.extension_number()), sent,
                        response);
      }
      case Request::kAllExtensionNumbersOfType: {
        const pb::Descriptor* type =
            pool->FindMessageTypeByName(request.all_extension_numbers_of_type());
        if (type == nullptr) {
          return Error(grpc::StatusCode::NOT_FOUND,
                       "type not found: " + request.all_extension_numbers_of_type(), response);
        }
        std::vector<const pb::FieldDescriptor*> extensions;
        pool->FindAllExtensions(type, &extensions);
        auto* out = response->mutable_all_extension_numbers_response();
        out->set_base_type_name(type->full_name());
        for (const pb::FieldDescriptor* f : extensions) out->add_extension_number(f->number());
        return;
      }
      default:
        return Error(grpc::StatusCode::UNIMPLEMENTED, "unknown reflection request", response);
    }
  }

  // The file and its dependencies not yet sent, dependencies first.
  static void SendFile(const pb::FileDescriptor* file, const char* what, const std::string& name,
                       std::set<std::string>* sent, Response* response) {
    if (file == nullptr) {
      return Error(grpc::StatusCode::NOT_FOUND, std::string(what) + " not found: " + name,
                   response);
    }
    auto* out = response->mutable_file_descriptor_response();
    std::vector<const pb::FileDescriptor*> order;
    Collect(file, sent, &order);
    if (order.empty()) order.push_back(file);  // asked again: send the file itself
    for (const pb::FileDescriptor* f : order) {
      pb::FileDescriptorProto proto;
      f->CopyTo(&proto);
      out->add_file_descriptor_proto(proto.SerializeAsString());
    }
  }

  static void Collect(const pb::FileDescriptor* file, std::set<std::string>* sent,
                      std::vector<const pb::FileDescriptor*>* order) {
    if (!sent->insert(file->name()).second) return;
    for (int i = 0; i < file->dependency_count(); ++i) Collect(file->dependency(i), sent, order);
    order->push_back(file);
  }

  static void Error(grpc::StatusCode code, const std::string& message, Response* response) {
    auto* e = response->mutable_error_response();
    e->set_error_code(static_cast<int>(code));
    e->set_error_message(message);
  }

  std::vector<std::string> services_;
};

}  // namespace

std::unique_ptr<grpc::Service> MakeReflectionV1(std::vector<std::string> services) {
  namespace r = ::grpc::reflection::v1;
  return std::make_unique<ReflectionService<r::ServerReflection::Service,
                                            r::ServerReflectionRequest, r::ServerReflectionResponse>>(
      std::move(services));
}

std::unique_ptr<grpc::Service> MakeReflectionV1Alpha(std::vector<std::string> services) {
  namespace r = ::grpc::reflection::v1alpha;
  return std::make_unique<ReflectionService<r::ServerReflection::Service,
                                            r::ServerReflectionRequest, r::ServerReflectionResponse>>(
      std::move(services));
}

}  // namespace fuzzygeo::server
