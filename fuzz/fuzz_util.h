// Shared by the fuzz targets: the verdict on exceptions (slgp::Error is the
// product's answer to bad input; any other exception is a finding), an
// in-memory file for readers that take a path, and the "repair" of the
// checksums and sizes a mutation almost never gets right, so the fuzzer also
// reaches the code behind them.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <typeinfo>
#include <vector>

#include <cxxabi.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

// UBSan's defaults for the targets, even when run by hand: every report is
// fatal and has a stack. UBSAN_OPTIONS adds to or overrides these.
extern "C" const char* __ubsan_default_options() { return "halt_on_error=1:print_stacktrace=1"; }

namespace slgp::fuzz {

inline std::string demangled(const std::type_info& type) {
  int status = 0;
  char* name = abi::__cxa_demangle(type.name(), nullptr, nullptr, &status);
  std::string text = status == 0 && name ? name : type.name();
  std::free(name);
  return text;
}

// Prints a finding and aborts, so libFuzzer saves the input as a crash.
[[noreturn]] inline void report_finding(const std::string& what) {
  std::fprintf(stderr, "\n==FINDING== %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// A finding unless `condition` holds (a property the product promises).
inline void require(bool condition, const char* property) {
  if (!condition) report_finding(std::string("property violated: ") + property);
}

// Findings already reported and not yet fixed, so a long run looks for new
// ones: the file named by SLGP_FUZZ_KNOWN_EXCEPTIONS (fuzz/run.sh passes
// fuzz/known_exceptions.txt) lists one text per line; an unexpected exception
// whose "TYPE: MESSAGE" contains one of them is counted, not reported.
inline bool is_known_finding(const std::string& description) {
  static const std::vector<std::string> known = [] {
    std::vector<std::string> lines;
    const char* path = std::getenv("SLGP_FUZZ_KNOWN_EXCEPTIONS");
    std::FILE* in = path ? std::fopen(path, "r") : nullptr;
    if (!in) return lines;
    char line[1024];
    while (std::fgets(line, sizeof line, in)) {
      std::string text(line);
      while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
      if (!text.empty() && text[0] != '#') lines.push_back(text);
    }
    std::fclose(in);
    return lines;
  }();
  for (const std::string& text : known) {
    if (description.find(text) != std::string::npos) {
      static bool said = false;
      if (!said) std::fprintf(stderr, "note: known finding, not reported again: %s\n", description.c_str());
      said = true;
      return true;
    }
  }
  return false;
}

// Runs `body`; slgp::Error (bad input, reported to the user) is expected,
// anything else thrown is a finding. With errors_expected = false (for
// functions documented never to throw) slgp::Error is a finding too.
template <typename Body>
void expect_only_product_errors(Body&& body, bool errors_expected = true) {
  try {
    body();
  } catch (const Error& error) {
    if (!errors_expected) {
      report_finding("slgp::Error from a function documented never to throw: " + std::string(error.what()));
    }
  } catch (const std::exception& error) {
    const std::string description = demangled(typeid(error)) + ": " + error.what();
    if (!is_known_finding(description)) report_finding("unexpected exception " + description);
  } catch (...) {
    report_finding("unexpected exception of a non-std type");
  }
}

// A file in memory (memfd) reachable by path, rewritten for every input: the
// readers under test take a path, and this avoids touching the disk. With
// SLGP_FUZZ_SAVE_FILE=PATH the bytes the reader sees (after any repair) are
// also written to PATH, to replay a finding through the real `slgp`.
class MemoryFile {
 public:
  MemoryFile() {
    fd_ = ::memfd_create("slgp-fuzz-input", MFD_CLOEXEC);
    if (fd_ < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~MemoryFile() { ::close(fd_); }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;

  // Replaces the file's contents; returns its path.
  const std::string& write(const uint8_t* data, size_t size) {
    if (::ftruncate(fd_, 0) != 0) std::abort();
    size_t done = 0;
    while (done < size) {
      const ssize_t n = ::pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      if (n <= 0) std::abort();
      done += static_cast<size_t>(n);
    }
    if (const char* save = std::getenv("SLGP_FUZZ_SAVE_FILE")) {
      if (std::FILE* out = std::fopen(save, "wb")) {
        std::fwrite(data, 1, size, out);
        std::fclose(out);
      }
    }
    return path_;
  }
  const std::string& write(const std::vector<uint8_t>& bytes) { return write(bytes.data(), bytes.size()); }

 private:
  int fd_ = -1;
  std::string path_;
};

// The body of a fuzz target whose reader takes a path to the input's bytes
// as they are: `check(path)` may throw only the product's errors.
template <typename Check>
int check_file_input(const uint8_t* input, size_t size, Check&& check) {
  static MemoryFile file;
  const std::string& path = file.write(input, size);
  expect_only_product_errors([&] { check(path); });
  return 0;
}

template <typename T>
T load_le(const std::vector<uint8_t>& bytes, size_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));
  return value;
}

template <typename T>
void store_le(std::vector<uint8_t>& bytes, size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

}  // namespace slgp::fuzz
