#include "server/auth/strict_json.h"

#include <exception>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <absl/container/flat_hash_set.h>
#include <absl/status/status.h>

#include "server/auth/text.h"

namespace rotsync::auth {
namespace {

using nlohmann::json;

// Thrown from the parser callback to stop at the first refusal; caught in
// parse_strict_json, never beyond it.
struct Refusal {
  std::string message;
};

}  // namespace

absl::StatusOr<json> parse_strict_json(std::string_view text) {
  // One set of member names per open container (empty for arrays), the
  // innermost last: a key event always belongs to the innermost object.
  // A hash set, not a list: a header of a thousand members must not cost a
  // million comparisons before its signature is even looked at.
  std::vector<absl::flat_hash_set<std::string>> open;
  const json::parser_callback_t callback = [&open](int /*depth*/,
                                                   json::parse_event_t event,
                                                   json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (open.size() >= kMaxJsonDepth) {
          throw Refusal{"is nested deeper than " + std::to_string(kMaxJsonDepth) +
                        " levels"};
        }
        open.emplace_back();
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!open.empty()) open.pop_back();
        break;
      case json::parse_event_t::key: {
        const auto& name = parsed.get_ref<const std::string&>();
        if (!open.empty() && !open.back().insert(name).second) {
          throw Refusal{"has a duplicate member " + quote(name)};
        }
        break;
      }
      case json::parse_event_t::value:
        break;
    }
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), callback);
  } catch (const Refusal& r) {
    return absl::InvalidArgumentError(r.message);
  } catch (const json::parse_error& e) {
    return absl::InvalidArgumentError("is not valid JSON (syntax error at byte " +
                                      std::to_string(e.byte) + ")");
  } catch (const json::exception&) {
    // out_of_range: a number beyond double (1e400).
    return absl::InvalidArgumentError("is not valid JSON (a number out of range)");
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("is too large to parse");
  } catch (const std::exception&) {
    return absl::InternalError("could not be parsed");
  }
}

}  // namespace rotsync::auth
