// Shared test helpers: temporary folders, running the `slgp` program, and
// named tolerances.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace slgp::test {

// Exact arithmetic of the simulator's float updates (a few ulps of ~20).
inline constexpr float kPhysicsTolerance = 1e-5f;

// A fresh folder under the test binary folder, removed at destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::path(SLGP_TEST_BINARY_DIR) / "tmp" /
            (std::string(info ? info->test_suite_name() : "suite") + "." + (info ? info->name() : "test"));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command line, capturing stdout and stderr.
inline CommandResult run_shell(const std::string& line) {
  const std::string command = line + " 2>&1";
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// Runs `slgp ARGS` through the shell, capturing stdout and stderr.
inline CommandResult run_slgp(const std::string& args) {
  return run_shell(std::string("'") + SLGP_SLGP_EXE + "' " + args);
}

// Runs `PREFIX slgp ARGS` (e.g. a `timeout` that sends a signal).
// `slgp ARGS` must exit with `exit_code`, print `message` (a substring) and
// never an internal error.
struct CommandCase {
  std::string args;
  int exit_code;
  std::string message;
};
inline void expect_command(const CommandCase& c) {
  const CommandResult r = run_slgp(c.args);
  EXPECT_EQ(r.exit_code, c.exit_code) << "slgp " << c.args << "\n" << r.output;
  EXPECT_NE(r.output.find(c.message), std::string::npos) << "slgp " << c.args << "\nexpected '" << c.message
                                                         << "' in:\n" << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << "slgp " << c.args << "\n" << r.output;
}
inline void expect_commands(const std::vector<CommandCase>& cases) {
  for (const CommandCase& c : cases) expect_command(c);
}

inline CommandResult run_slgp_with_shell_prefix(const std::string& prefix, const std::string& args) {
  return run_shell(prefix + " '" + SLGP_SLGP_EXE + "' " + args);
}

}  // namespace slgp::test
