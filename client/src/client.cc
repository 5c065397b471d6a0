#include "rotsync/client/client.h"

#include <set>
#include <utility>

#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include "connection.h"
#include "convert.h"
#include "credentials_internal.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace rotsync::client {
namespace internal {

absl::Status Connection::prepare_unary(grpc::ClientContext& context) const {
  if (options.call_timeout.count() > 0) {
    context.set_deadline(std::chrono::system_clock::now() +
                         options.call_timeout);
  }
  context.set_wait_for_ready(options.wait_for_ready);
  return attach_token(options.token, context);
}

absl::Status Connection::prepare_stream(grpc::ClientContext& context) const {
  context.set_wait_for_ready(options.wait_for_ready);
  return attach_token(options.token, context);
}

}  // namespace internal

namespace {

using internal::Connection;
using internal::from_proto;
using internal::to_absl;
using internal::to_proto;

template <typename Request, typename Response, typename Method>
absl::Status unary(const Connection& c, Method method, const Request& request,
                   Response* response) {
  grpc::ClientContext context;
  if (absl::Status s = c.prepare_unary(context); !s.ok()) return s;
  return to_absl((c.stub.get()->*method)(&context, request, response));
}

// Follows next_page_token until it is empty. `fetch(token)` returns one
// page; a token seen before would loop forever, so it is an error.
template <typename T, typename Fetch>
absl::StatusOr<std::vector<T>> all_pages(Fetch fetch) {
  std::vector<T> all;
  std::set<std::string> seen;
  std::string token;
  for (;;) {
    absl::StatusOr<Page<T>> page = fetch(token);
    if (!page.ok()) return page.status();
    for (T& item : page->items) all.push_back(std::move(item));
    if (page->next_page_token.empty()) return all;
    if (!seen.insert(page->next_page_token).second) {
      return absl::InternalError("the server returned the page token '" +
                                 page->next_page_token +
                                 "' twice; stopped listing");
    }
    token = std::move(page->next_page_token);
  }
}

// Waits for the channel to connect when the options ask for it.
absl::Status wait_connected(const Connection& c, const std::string& what) {
  const std::chrono::milliseconds timeout = c.options.connect_timeout;
  if (timeout.count() > 0 &&
      !c.channel->WaitForConnected(std::chrono::system_clock::now() + timeout)) {
    return absl::UnavailableError("could not connect to " + what + " within " +
                                  std::to_string(timeout.count()) + " ms");
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Client> Client::connect(std::string address,
                                       ConnectOptions options) {
  if (address.empty()) {
    return absl::InvalidArgumentError("address: must not be empty");
  }
  if (options.token && !options.allow_plaintext_token &&
      internal::is_plaintext(options.credentials) &&
      !internal::is_loopback_target(address)) {
    return absl::FailedPreconditionError(
        "refusing to send a bearer token in clear to " + address +
        ", which is not a loopback address (anyone on the path could read and "
        "replay it): connect over TLS (ConnectOptions::credentials, e.g. "
        "tls_credentials()), or set ConnectOptions::allow_plaintext_token if "
        "something else encrypts the link");
  }
  auto connection = std::make_shared<Connection>();
  connection->address = std::move(address);
  connection->options = std::move(options);
  grpc::ChannelArguments args;
  if (!connection->options.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(connection->options.tls_server_name);
  }
  connection->channel = grpc::CreateCustomChannel(
      connection->address,
      connection->options.credentials ? connection->options.credentials
                                      : grpc::InsecureChannelCredentials(),
      args);
  connection->stub = v1::RotsyncService::NewStub(connection->channel);
  if (absl::Status s = wait_connected(*connection, connection->address); !s.ok()) return s;
  return Client(std::move(connection));
}

absl::StatusOr<Client> Client::from_channel(std::shared_ptr<grpc::Channel> channel,
                                            ConnectOptions options) {
  if (channel == nullptr) {
    return absl::InvalidArgumentError("channel: must not be null");
  }
  auto connection = std::make_shared<Connection>();
  connection->options = std::move(options);
  connection->channel = std::move(channel);
  connection->stub = v1::RotsyncService::NewStub(connection->channel);
  if (absl::Status s = wait_connected(*connection, "the channel's server"); !s.ok()) return s;
  return Client(std::move(connection));
}

absl::StatusOr<HealthStatus> Client::health(std::string_view service) const {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(std::string(service));
  grpc::health::v1::HealthCheckResponse response;
  grpc::ClientContext context;
  if (absl::Status s = connection_->prepare_unary(context); !s.ok()) return s;
  // A stub per call: health checks are rare, and Connection stays about
  // the rotsync service.
  const auto stub = grpc::health::v1::Health::NewStub(connection_->channel);
  if (absl::Status s = to_absl(stub->Check(&context, request, &response)); !s.ok()) return s;
  switch (response.status()) {
    case grpc::health::v1::HealthCheckResponse::SERVING: return HealthStatus::kServing;
    case grpc::health::v1::HealthCheckResponse::NOT_SERVING: return HealthStatus::kNotServing;
    case grpc::health::v1::HealthCheckResponse::SERVICE_UNKNOWN:
      return HealthStatus::kServiceUnknown;
    default: return HealthStatus::kUnknown;
  }
}

const char* health_status_name(HealthStatus s) noexcept {
  switch (s) {
    case HealthStatus::kServing: return "SERVING";
    case HealthStatus::kNotServing: return "NOT_SERVING";
    case HealthStatus::kServiceUnknown: return "SERVICE_UNKNOWN";
    case HealthStatus::kUnknown: break;
  }
  return "UNKNOWN";
}

const std::string& Client::address() const noexcept {
  return connection_->address;
}

absl::StatusOr<Room> Client::create_room(std::string_view room_id,
                                         double tick_hz) const {
  v1::CreateRoomRequest request;
  request.set_room_id(std::string(room_id));
  request.set_tick_hz(tick_hz);
  v1::CreateRoomResponse response;
  absl::Status s = unary(*connection_, &v1::RotsyncService::Stub::CreateRoom,
                         request, &response);
  if (!s.ok()) return s;
  return from_proto(response.room());
}

absl::StatusOr<Room> Client::get_room(std::string_view room_id) const {
  v1::GetRoomRequest request;
  request.set_room_id(std::string(room_id));
  v1::GetRoomResponse response;
  absl::Status s = unary(*connection_, &v1::RotsyncService::Stub::GetRoom,
                         request, &response);
  if (!s.ok()) return s;
  return from_proto(response.room());
}

absl::StatusOr<Page<Room>> Client::list_rooms_page(
    std::uint32_t page_size, std::string_view page_token) const {
  v1::ListRoomsRequest request;
  request.set_page_size(page_size);
  request.set_page_token(std::string(page_token));
  v1::ListRoomsResponse response;
  absl::Status s = unary(*connection_, &v1::RotsyncService::Stub::ListRooms,
                         request, &response);
  if (!s.ok()) return s;
  Page<Room> page;
  page.items.reserve(static_cast<std::size_t>(response.rooms_size()));
  for (const v1::Room& r : response.rooms()) page.items.push_back(from_proto(r));
  page.next_page_token = response.next_page_token();
  return page;
}

absl::StatusOr<std::vector<Room>> Client::list_rooms(
    std::uint32_t page_size) const {
  return all_pages<Room>([&](const std::string& token) {
    return list_rooms_page(page_size, token);
  });
}

absl::Status Client::delete_room(std::string_view room_id) const {
  v1::DeleteRoomRequest request;
  request.set_room_id(std::string(room_id));
  v1::DeleteRoomResponse response;
  return unary(*connection_, &v1::RotsyncService::Stub::DeleteRoom, request,
               &response);
}

absl::StatusOr<Object> Client::create_object(std::string_view room_id,
                                             const ObjectCreate& object) const {
  v1::CreateObjectRequest request;
  request.set_room_id(std::string(room_id));
  request.set_object_id(object.object_id);
  to_proto(object.orientation, request.mutable_orientation());
  request.set_max_speed_rad_per_s(object.max_speed_rad_per_s);
  request.set_owner(object.owner);
  if (object.position) to_proto(*object.position, request.mutable_position());
  v1::CreateObjectResponse response;
  absl::Status s = unary(*connection_, &v1::RotsyncService::Stub::CreateObject,
                         request, &response);
  if (!s.ok()) return s;
  return from_proto(response.object());
}

absl::StatusOr<Object> Client::get_object(std::string_view room_id,
                                          std::string_view object_id) const {
  v1::GetObjectRequest request;
  request.set_room_id(std::string(room_id));
  request.set_object_id(std::string(object_id));
  v1::GetObjectResponse response;
  absl::Status s = unary(*connection_, &v1::RotsyncService::Stub::GetObject,
                         request, &response);
  if (!s.ok()) return s;
  return from_proto(response.object());
}

absl::StatusOr<Page<Object>> Client::list_objects_page(
    std::string_view room_id, std::uint32_t page_size,
    std::string_view page_token) const {
  v1::ListObjectsRequest request;
  request.set_room_id(std::string(room_id));
  request.set_page_size(page_size);
  request.set_page_token(std::string(page_token));
  v1::ListObjectsResponse response;
  absl::Status s = unary(*connection_, &v1::RotsyncService::Stub::ListObjects,
                         request, &response);
  if (!s.ok()) return s;
  Page<Object> page;
  page.items.reserve(static_cast<std::size_t>(response.objects_size()));
  for (const v1::Object& o : response.objects()) {
    page.items.push_back(from_proto(o));
  }
  page.next_page_token = response.next_page_token();
  return page;
}

absl::StatusOr<std::vector<Object>> Client::list_objects(
    std::string_view room_id, std::uint32_t page_size) const {
  return all_pages<Object>([&](const std::string& token) {
    return list_objects_page(room_id, page_size, token);
  });
}

absl::Status Client::delete_object(std::string_view room_id,
                                   std::string_view object_id) const {
  v1::DeleteObjectRequest request;
  request.set_room_id(std::string(room_id));
  request.set_object_id(std::string(object_id));
  v1::DeleteObjectResponse response;
  return unary(*connection_, &v1::RotsyncService::Stub::DeleteObject, request,
               &response);
}

absl::Status Client::set_object_speed(std::string_view room_id,
                                      std::string_view object_id,
                                      double max_speed_rad_per_s) const {
  v1::SetObjectSpeedRequest request;
  request.set_room_id(std::string(room_id));
  request.set_object_id(std::string(object_id));
  request.set_max_speed_rad_per_s(max_speed_rad_per_s);
  v1::SetObjectSpeedResponse response;
  return unary(*connection_, &v1::RotsyncService::Stub::SetObjectSpeed,
               request, &response);
}

absl::StatusOr<math::Quat> Client::set_target(std::string_view room_id,
                                              std::string_view object_id,
                                              const Target& target) const {
  v1::SetTargetRequest request;
  request.set_room_id(std::string(room_id));
  request.set_object_id(std::string(object_id));
  to_proto(target, request.mutable_target());
  v1::SetTargetResponse response;
  absl::Status s = unary(*connection_, &v1::RotsyncService::Stub::SetTarget,
                         request, &response);
  if (!s.ok()) return s;
  return from_proto(response.resolved());
}

absl::StatusOr<std::uint32_t> Client::batch_set_targets(
    std::string_view room_id, const TargetList& targets) const {
  v1::BatchSetTargetsRequest request;
  request.set_room_id(std::string(room_id));
  to_proto(targets, request.mutable_targets());
  v1::BatchSetTargetsResponse response;
  absl::Status s = unary(*connection_,
                         &v1::RotsyncService::Stub::BatchSetTargets, request,
                         &response);
  if (!s.ok()) return s;
  return response.accepted_count();
}

}  // namespace rotsync::client
