#include "cli/run.h"

#include <cctype>
#include <exception>
#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace rotsync::cli {
namespace {

// The deepest subcommand the parse reached, and its command path
// ("rotsync math convert"), to say which command an error belongs to.
const CLI::App* deepest(const CLI::App& app, std::string& path) {
  const CLI::App* current = &app;
  path = app.get_name();
  for (;;) {
    const auto subs = current->get_subcommands();
    if (subs.empty()) return current;
    current = subs.front();
    path += " " + current->get_name();
  }
}

std::string subcommand_names(const CLI::App& app) {
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (!names.empty()) names += ", ";
    names += sub->get_name();
  }
  return names;
}

// CLI11 takes "-5" and "-0.5" for negative numbers but "-.5" for the short
// option "-." (an error). Written "-0.5" it is the number the user meant;
// no option name starts with '.', so nothing else changes meaning.
std::vector<std::string> normalized_args(int argc, const char* const* argv) {
  std::vector<std::string> args(argv, argv + argc);
  for (std::size_t i = 1; i < args.size(); ++i) {
    std::string& a = args[i];
    if (a.size() > 2 && a[0] == '-' && a[1] == '.' &&
        std::isdigit(static_cast<unsigned char>(a[2]))) {
      a.insert(1, "0");
    }
  }
  return args;
}

}  // namespace

int run(CLI::App& app, int argc, const char* const* argv, std::ostream& out,
        std::ostream& err) {
  std::string path;
  try {
    const std::vector<std::string> args = normalized_args(argc, argv);
    std::vector<const char*> pointers;
    for (const std::string& a : args) pointers.push_back(a.c_str());
    app.parse(argc, pointers.data());
    return kExitOk;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::ParseError& e) {
    const CLI::App* where = deepest(app, path);
    std::string message = e.what();
    if (e.get_name() == "RequiredError" &&
        message == "A subcommand is required") {
      // "rotsync math frobnicate" lands here too, with the unknown word
      // left over: name it.
      std::string unknown;
      for (const std::string& word : where->remaining()) {
        unknown += (unknown.empty() ? "" : " ") + word;
      }
      message = (unknown.empty() ? "" : "unknown '" + unknown + "': ") +
                "a subcommand is required, one of: " + subcommand_names(*where);
    }
    err << path << ": " << message << " (see '" << path << " --help')\n";
    return kExitUsage;
  } catch (const UsageError& e) {
    deepest(app, path);
    err << path << ": " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    deepest(app, path);
    err << path << ": internal error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace rotsync::cli
