#include "cli_common.h"

#include <unistd.h>

#include <csignal>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::app {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

std::vector<float> parse_numbers(const std::string& text, size_t count, const std::string& option,
                                 const std::string& names) {
  std::vector<float> values;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string piece = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    size_t used = 0;
    float value = 0;
    try {
      value = std::stof(piece, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < piece.size() && piece[used] == ' ') ++used;
    if (piece.empty() || used != piece.size() || !std::isfinite(value)) {
      throw Error(fmt::format("{} expects {} numbers {}, but '{}' is not a finite number", option, count, names,
                              piece));
    }
    values.push_back(value);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (values.size() != count) {
    throw Error(fmt::format("{} expects {} numbers {}, got {} in '{}'", option, count, names, values.size(), text));
  }
  return values;
}

bool stdout_is_terminal() { return ::isatty(STDOUT_FILENO) == 1; }

bool use_color() { return stdout_is_terminal() && std::getenv("NO_COLOR") == nullptr; }

void print_json(const nlohmann::ordered_json& j) { std::cout << j.dump(2) << std::endl; }

void write_json_file(const std::string& path, const nlohmann::ordered_json& j) {
  const std::string text = j.dump(2) + "\n";
  AtomicFileWriter out(path);
  out.write_bytes(text.data(), text.size());
  out.commit();
}

std::string format_duration(double seconds) {
  if (seconds < 1.0) return fmt::format("{:.0f} ms", seconds * 1000);
  if (seconds < 60.0) return fmt::format("{:.1f} s", seconds);
  const auto total = static_cast<long>(seconds + 0.5);
  if (total < 3600) return fmt::format("{}m {:02}s", total / 60, total % 60);
  return fmt::format("{}h {:02}m", total / 3600, (total % 3600) / 60);
}

ProgressBar::ProgressBar(std::string label, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      enabled_(::isatty(STDOUT_FILENO) == 1 && ::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() { finish(); }

void ProgressBar::update(int64_t done, int64_t total) {
  if (!enabled_ || total <= 0) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && done < total && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  drawn_ = true;
  const double fraction = std::clamp(static_cast<double>(done) / total, 0.0, 1.0);
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 ? (total - done) / rate : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  fmt::print(stderr, "\r{} [{}{}] {:5.1f}%  {}/{} {}  {:.3g} {}/s  ETA {:.0f}s \x1b[K", label_,
             std::string(filled, '#'), std::string(kWidth - filled, ' '), 100 * fraction, done, total, unit_, rate,
             unit_, eta);
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (enabled_ && drawn_) {
    fmt::print(stderr, "\r\x1b[K");
    std::fflush(stderr);
    drawn_ = false;
  }
}

CancelToken& interrupt_token() {
  static CancelToken token;
  return token;
}

namespace {
extern "C" void on_interrupt(int) {
  // A second signal ends the process at once.
  if (interrupt_token().requested.exchange(true)) std::_Exit(130);
}
}  // namespace

void install_interrupt_handlers() {
  interrupt_token();  // construct before any signal can arrive
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}

}  // namespace slgp::app
