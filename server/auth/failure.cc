#include "server/auth/failure.h"

namespace rotsync::auth {

std::string_view failure_label(Failure failure) {
  switch (failure) {
    case Failure::kMissing:
      return "missing";
    case Failure::kMalformed:
      return "malformed";
    case Failure::kTooLarge:
      return "too_large";
    case Failure::kUnknownKey:
      return "unknown_kid";
    case Failure::kAlgorithm:
      return "algorithm";
    case Failure::kBadSignature:
      return "bad_signature";
    case Failure::kExpired:
      return "expired";
    case Failure::kNotYetValid:
      return "not_yet_valid";
    case Failure::kWrongAudience:
      return "wrong_audience";
    case Failure::kWrongIssuer:
      return "wrong_issuer";
    case Failure::kLifetime:
      return "lifetime";
    case Failure::kBadClaims:
      return "bad_claims";
  }
  return "malformed";
}

}  // namespace rotsync::auth
