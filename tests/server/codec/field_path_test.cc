#include "server/codec/field_path.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace rotsync::codec {
namespace {

using testing::message;

TEST(FieldPath, JoinsChildrenAndIndices) {
  const FieldPath root("targets");
  EXPECT_EQ(root.index(3).child("target").child("euler").child("sequence").str(),
            "targets[3].target.euler.sequence");
  EXPECT_EQ(root.index(0).index(12).str(), "targets[0][12]");
}

TEST(FieldPath, EmptyRootGivesBareChildNames) {
  const FieldPath root;
  EXPECT_TRUE(root.empty());
  EXPECT_EQ(root.str(), "");
  EXPECT_EQ(root.child("room_id").str(), "room_id");
  EXPECT_FALSE(root.child("room_id").empty());
  EXPECT_FALSE(root.index(2).empty());
  EXPECT_EQ(root.child("object_ids").index(2).str(), "object_ids[2]");
}

TEST(FieldPath, ErrorsNameTheField) {
  const absl::Status s =
      field_error(absl::StatusCode::kFailedPrecondition,
                  FieldPath("target").child("look_at_point"), "no position");
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(message(s), "target.look_at_point: no position");
  EXPECT_EQ(message(invalid_argument(FieldPath(), "bad")), "bad");
}

TEST(FieldPath, WithFieldKeepsCodeAndPrefixes) {
  const absl::Status inner = absl::NotFoundError("object 'a' not found");
  const absl::Status s = with_field(inner, FieldPath("targets").index(7));
  EXPECT_EQ(s.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(message(s), "targets[7]: object 'a' not found");
  EXPECT_TRUE(with_field(absl::OkStatus(), "x").ok());
}

}  // namespace
}  // namespace rotsync::codec
