// Shared pieces of the command-line layer: parsing of comma-separated
// numbers, the progress bar, terminal detection and JSON printing. Nothing
// here knows about a particular command.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "slgp/engine/progress.h"

namespace slgp::app {

// The exit codes of `slgp` (README, "Exit codes").
inline constexpr int kExitOk = 0, kExitUserError = 1, kExitInternalError = 2, kExitRejectedInstruction = 3,
                     kExitInterrupted = 130;

// "a,b,c" -> {"a", "b", "c"}; an empty item ("a,,b", "a,", "") throws
// slgp::Error naming `option`.
std::vector<std::string> split_list(const std::string& text, const std::string& option = "the list");

// Parses "a,b,c" into exactly `count` finite decimal floats; throws slgp::Error
// naming the option (e.g. "--state expects 4 numbers x,y,vx,vy, got '1,2'").

std::vector<float> parse_numbers(const std::string& text, size_t count, const std::string& option,
                                 const std::string& names);

// Every numeric option of `app` and its subcommands, recursively, gets a check
// run before CLI11 converts the text: floating options accept finite decimal
// numbers only (no inf, nan or hex), integer options decimal digits only (no
// sign on unsigned ones, no 0x/0b prefixes, no exponent).
void check_numeric_options(CLI::App& app);
// "must be at least N" with the value, for counts (CLI::PositiveNumber prints a 309-digit range).
CLI::Validator at_least(long long minimum);

// --threads: 0 means every core; a negative count throws slgp::Error.
int resolve_threads(int requested, const std::string& option = "--threads");

bool stdout_is_terminal();
// True when colours should be used on stdout: a terminal, and NO_COLOR unset.
bool use_color();

void print_json(const nlohmann::ordered_json& j);
// While one lives on a thread, print_json on that thread appends to `printed`
// instead of writing to stdout (cli_app.h: the Python module's commands).
struct JsonCapture {
  JsonCapture();
  ~JsonCapture();
  JsonCapture(const JsonCapture&) = delete;
  JsonCapture& operator=(const JsonCapture&) = delete;
  std::vector<nlohmann::ordered_json> printed;

 private:
  JsonCapture* previous_;
};
// Writes JSON (indented) atomically: temporary file, then rename.
void write_json_file(const std::string& path, const nlohmann::ordered_json& j);
// `text` single-quoted for the shell (emitted job files).
std::string shell_quoted(const std::string& text);
// The running executable (emitted jobs call this very build), or "slgp".
std::string this_program();
// "1m 05s", "42.0 s", "850 ms".
std::string format_duration(double seconds);

// A one-line progress bar on stderr, drawn only when stdout and stderr are
// terminals; otherwise every call is a no-op.
class ProgressBar {
 public:
  ProgressBar(std::string label, std::string unit);
  ~ProgressBar();
  void update(int64_t done, int64_t total);
  void finish();
  ProgressFn callback() {
    return [this](int64_t done, int64_t total) { update(done, total); };
  }

 private:
  std::string label_, unit_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// The process-wide token set by SIGINT/SIGTERM (installed by main()).
CancelToken& interrupt_token();
void install_interrupt_handlers();

}  // namespace slgp::app
