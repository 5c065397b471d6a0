#include "server/auth/failure.h"

#include <set>
#include <string>

#include <gtest/gtest.h>

namespace rotsync::auth {
namespace {

TEST(FailureLabel, NamesEveryFailure) {
  const std::pair<Failure, std::string_view> cases[] = {
      {Failure::kMissing, "missing"},
      {Failure::kMalformed, "malformed"},
      {Failure::kTooLarge, "too_large"},
      {Failure::kUnknownKey, "unknown_kid"},
      {Failure::kAlgorithm, "algorithm"},
      {Failure::kBadSignature, "bad_signature"},
      {Failure::kExpired, "expired"},
      {Failure::kNotYetValid, "not_yet_valid"},
      {Failure::kWrongAudience, "wrong_audience"},
      {Failure::kWrongIssuer, "wrong_issuer"},
      {Failure::kLifetime, "lifetime"},
      {Failure::kBadClaims, "bad_claims"},
  };
  std::set<std::string_view> seen;
  for (const auto& [failure, label] : cases) {
    EXPECT_EQ(failure_label(failure), label);
    seen.insert(failure_label(failure));
  }
  EXPECT_EQ(seen.size(), std::size(cases));
}

}  // namespace
}  // namespace rotsync::auth
