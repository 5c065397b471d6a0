// The rotsync.v1 request messages, numbered for the request fuzz target:
// an input's first byte, modulo kRequestTypes, selects the message its
// other bytes are parsed as. The seeds (seeds.cc) are written with the same
// numbers.
#pragma once

#include <cstddef>
#include <memory>

#include "rotsync/v1/rotsync.pb.h"

namespace rotsync::fuzz {

enum RequestType : unsigned {
  kCreateRoom,
  kGetRoom,
  kListRooms,
  kDeleteRoom,
  kCreateObject,
  kGetObject,
  kListObjects,
  kDeleteObject,
  kSetObjectSpeed,
  kSetTarget,
  kBatchSetTargets,
  kPushTargets,
  kSubscribe,
  kSync,
  kRequestTypes
};

inline std::unique_ptr<google::protobuf::Message> new_request(unsigned type) {
  switch (type) {
    case kCreateRoom: return std::make_unique<v1::CreateRoomRequest>();
    case kGetRoom: return std::make_unique<v1::GetRoomRequest>();
    case kListRooms: return std::make_unique<v1::ListRoomsRequest>();
    case kDeleteRoom: return std::make_unique<v1::DeleteRoomRequest>();
    case kCreateObject: return std::make_unique<v1::CreateObjectRequest>();
    case kGetObject: return std::make_unique<v1::GetObjectRequest>();
    case kListObjects: return std::make_unique<v1::ListObjectsRequest>();
    case kDeleteObject: return std::make_unique<v1::DeleteObjectRequest>();
    case kSetObjectSpeed: return std::make_unique<v1::SetObjectSpeedRequest>();
    case kSetTarget: return std::make_unique<v1::SetTargetRequest>();
    case kBatchSetTargets: return std::make_unique<v1::BatchSetTargetsRequest>();
    case kPushTargets: return std::make_unique<v1::PushTargetsRequest>();
    case kSubscribe: return std::make_unique<v1::SubscribeRequest>();
    default: return std::make_unique<v1::SyncRequest>();
  }
}

}  // namespace rotsync::fuzz
