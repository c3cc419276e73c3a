// Shared pieces of the command-line layer: parsing of comma-separated
// numbers, the progress bar, terminal detection and JSON printing. Nothing
// here knows about a particular command.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/progress.h"

namespace slgp::app {

// Parses "a,b,c" into exactly `count` finite floats; throws slgp::Error naming
// the option (e.g. "--state expects 4 numbers x,y,vx,vy, got '1,2'").
// "a,b,,c" -> {"a", "b", "c"} (empty items dropped).
std::vector<std::string> split_list(const std::string& text);

std::vector<float> parse_numbers(const std::string& text, size_t count, const std::string& option,
                                 const std::string& names);

bool stdout_is_terminal();
// True when colours should be used on stdout: a terminal, and NO_COLOR unset.
bool use_color();

void print_json(const nlohmann::ordered_json& j);
// Writes JSON (indented) atomically: temporary file, then rename.
void write_json_file(const std::string& path, const nlohmann::ordered_json& j);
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
