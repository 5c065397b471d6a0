// The replay driver: a main() for a fuzz target in builds without libFuzzer
// (gcc, the sanitizer builds). It runs the target once on every file of the
// corpus directories (and on files) named on the command line, in sorted
// order, so that ctest replays the checked-in corpora on every run.
//
//   rotsync_fuzz_token_replay tests/fuzz/corpus/token [more dirs or files]
//
// It fails (exit 1) when a directory is missing or holds no file, so that
// a misspelt path cannot pass by replaying nothing. A broken invariant or a
// sanitizer finding aborts inside the target, as under libFuzzer.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
// Optional, as in libFuzzer.
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) __attribute__((weak));

namespace {

// The whole file, in a buffer of exactly its size: a read past the end of
// the input is then an AddressSanitizer finding, as under libFuzzer.
bool read_file(const std::filesystem::path& path, std::vector<std::uint8_t>& out) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out.resize(static_cast<std::size_t>(size));
  out.shrink_to_fit();
  in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size()));
  return static_cast<std::uintmax_t>(in.gcount()) == size;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR_OR_FILE...\n", argv[0]);
    return 2;
  }
  if (LLVMFuzzerInitialize != nullptr) LLVMFuzzerInitialize(&argc, &argv);
  std::size_t total = 0;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path arg(argv[i]);
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    if (std::filesystem::is_directory(arg, ec)) {
      for (const auto& entry : std::filesystem::directory_iterator(arg, ec)) {
        if (entry.is_regular_file()) files.push_back(entry.path());
      }
      if (ec) {
        std::fprintf(stderr, "%s: cannot list: %s\n", argv[i], ec.message().c_str());
        return 1;
      }
      if (files.empty()) {
        std::fprintf(stderr, "%s: no input files\n", argv[i]);
        return 1;
      }
    } else if (std::filesystem::is_regular_file(arg, ec)) {
      files.push_back(arg);
    } else {
      std::fprintf(stderr, "%s: no such file or directory\n", argv[i]);
      return 1;
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::vector<std::uint8_t> bytes;
      if (!read_file(f, bytes)) {
        std::fprintf(stderr, "%s: cannot read\n", f.c_str());
        return 1;
      }
      LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    }
    std::printf("%s: replayed %zu inputs\n", argv[i], files.size());
    total += files.size();
  }
  std::printf("replayed %zu inputs in all\n", total);
  return 0;
}
