#include "cli_common.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <ctime>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"
#include "slgp/engine/parallel.h"

namespace slgp::app {

std::vector<std::string> split_list(const std::string& text, const std::string& option) {
  std::vector<std::string> items;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const size_t first = item.find_first_not_of(' '), last = item.find_last_not_of(' ');
    item = first == std::string::npos ? std::string() : item.substr(first, last - first + 1);
    if (item.empty()) {
      throw Error(fmt::format("{} has an empty item in '{}': give comma-separated names without blanks", option, text));
    }
    items.push_back(std::move(item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return items;
}

namespace {

bool is_decimal_float(const std::string& text) {
  // [-+]digits[.digits][e[-+]digits] or [-+].digits..., and finite.
  size_t i = 0;
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
  size_t digits = 0;
  while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) ++i, ++digits;
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
    size_t exponent = 0;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) ++i, ++exponent;
    if (exponent == 0) return false;
  }
  if (i != text.size()) return false;
  return std::isfinite(std::strtod(text.c_str(), nullptr));
}

bool is_decimal_integer(const std::string& text, bool allow_sign) {
  size_t i = 0;
  if (allow_sign && i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
  if (i == text.size()) return false;
  for (; i < text.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(text[i]))) return false;
  }
  return true;
}

}  // namespace

void check_numeric_options(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& text) {
        return is_decimal_float(text) ? std::string()
                                      : fmt::format("expects a finite decimal number, got '{}'", text);
      },
      "", "finite");
  const CLI::Validator whole(
      [](std::string& text) {
        return is_decimal_integer(text, true) ? std::string()
                                              : fmt::format("expects a whole decimal number, got '{}'", text);
      },
      "", "integer");
  const CLI::Validator natural(
      [](std::string& text) {
        return is_decimal_integer(text, false)
                   ? std::string()
                   : fmt::format("expects a whole decimal number of at least 0, got '{}'", text);
      },
      "", "natural");
  for (CLI::Option* option : app.get_options()) {
    std::string type = option->get_type_name();  // "INT", or "INT:>= 1" / "INT in [1 - 9]" with a validator
    type = type.substr(0, type.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZ"));
    if (type == "FLOAT") option->check(finite);
    else if (type == "INT") option->check(whole);
    else if (type == "UINT") option->check(natural);
  }
  for (CLI::App* sub : app.get_subcommands({})) check_numeric_options(*sub);
}

CLI::Validator at_least(long long minimum) {
  return CLI::Validator(
      [minimum](std::string& text) {
        const long long value = std::strtoll(text.c_str(), nullptr, 10);
        return value >= minimum ? std::string() : fmt::format("must be at least {} (got {})", minimum, text);
      },
      fmt::format(">= {}", minimum), "at_least");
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
    std::string trimmed = piece;
    while (!trimmed.empty() && trimmed.front() == ' ') trimmed.erase(trimmed.begin());
    while (!trimmed.empty() && trimmed.back() == ' ') trimmed.pop_back();
    if (is_decimal_float(trimmed)) {
      value = std::strtof(trimmed.c_str(), nullptr);
      used = piece.size();
    }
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

int resolve_threads(int requested, const std::string& option) {
  if (requested < 0) throw Error(fmt::format("{} must be at least 0, 0 for every core (got {})", option, requested));
  if (requested > 1024) throw Error(fmt::format("{} must be at most 1024 (got {})", option, requested));
  return resolve_thread_count(requested);
}

bool stdout_is_terminal() { return ::isatty(STDOUT_FILENO) == 1; }

bool use_color() { return stdout_is_terminal() && std::getenv("NO_COLOR") == nullptr; }

namespace {
thread_local JsonCapture* json_capture = nullptr;
}  // namespace

JsonCapture::JsonCapture() : previous_(json_capture) { json_capture = this; }
JsonCapture::~JsonCapture() { json_capture = previous_; }

void print_json(const nlohmann::ordered_json& j) {
  if (json_capture) {
    json_capture->printed.push_back(j);
    return;
  }
  std::cout << j.dump(2) << std::endl;
}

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
// Monotonic milliseconds of the first signal (0: none yet).
std::atomic<int64_t> first_signal_ms{0};

int64_t monotonic_ms() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
  return static_cast<int64_t>(now.tv_sec) * 1000 + now.tv_nsec / 1'000'000 + 1;
}

extern "C" void on_interrupt(int) {
  // A second signal ends the process at once — a second Ctrl-C, not the copy
  // that arrives with the first (GNU timeout signals the command and then its
  // process group, so the command gets the same signal twice within microseconds).
  const int64_t now = monotonic_ms();
  int64_t expected = 0;
  if (first_signal_ms.compare_exchange_strong(expected, now)) {
    interrupt_token().requested = true;
    return;
  }
  if (now - expected >= 500) std::_Exit(130);
}
}  // namespace

void install_interrupt_handlers() {
  interrupt_token();  // construct before any signal can arrive
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}

std::string shell_quoted(const std::string& text) {
  std::string out = "'";
  for (char ch : text) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

std::string this_program() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("slgp") : self.string();
}

}  // namespace slgp::app
