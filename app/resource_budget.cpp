#include "resource_budget.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::app {
namespace {

std::string& cap_text() {
  static std::string text;  // empty: the default
  return text;
}

double machine_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 8.0 * (1ull << 30);
}

}  // namespace

uint64_t parse_bytes(const std::string& text, const std::string& option) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  std::string suffix = end ? std::string(end) : std::string();
  if (!suffix.empty() && (suffix.back() == 'B' || suffix.back() == 'b')) suffix.pop_back();
  if (!suffix.empty() && (suffix.back() == 'i')) suffix.pop_back();
  double scale = 0;
  if (suffix.empty()) scale = 1;
  else if (suffix == "K" || suffix == "k") scale = 1ull << 10;
  else if (suffix == "M" || suffix == "m") scale = 1ull << 20;
  else if (suffix == "G" || suffix == "g") scale = 1ull << 30;
  else if (suffix == "T" || suffix == "t") scale = 1ull << 40;
  const double bytes = value * scale;
  if (end == text.c_str() || scale == 0 || !std::isfinite(bytes) || bytes < 1 || bytes > 1e18) {
    throw Error(fmt::format("{} expects a size such as 512M, 8G or 1.5T (got '{}')", option, text));
  }
  return static_cast<uint64_t>(bytes);
}

void add_max_memory_option(CLI::App* command) {
  command
      ->add_option("--max-memory", cap_text(),
                   "Refuse sizes that would take more memory than this (512M, 8G, 1.5T; default: half of this "
                   "machine's memory)")
      ->check(CLI::Validator(
          [](std::string& text) {
            try {
              parse_bytes(text, "--max-memory");
              return std::string();
            } catch (const Error& e) {
              return std::string(e.what());
            }
          },
          "SIZE", "size"));
}

uint64_t memory_cap() {
  return cap_text().empty() ? static_cast<uint64_t>(machine_memory() / 2) : parse_bytes(cap_text(), "--max-memory");
}

std::string memory_cap_origin() {
  if (!cap_text().empty()) return fmt::format("--max-memory {}", cap_text());
  return fmt::format("half of this machine's {}", format_bytes(machine_memory()));
}

std::string format_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024 && u < 6) bytes /= 1024, ++u;
  return u == 0 ? fmt::format("{:.0f} B", bytes) : fmt::format("{:.1f} {}", bytes, units[u]);
}

void check_memory(const std::string& what, double bytes) {
  const uint64_t cap = memory_cap();
  if (bytes <= static_cast<double>(cap)) return;
  throw Error(fmt::format("{} would take about {} of memory, more than the cap of {} ({}): ask for less, or raise "
                          "the cap with --max-memory",
                          what, format_bytes(bytes), format_bytes(static_cast<double>(cap)), memory_cap_origin()));
}

void check_planner_memory(const planner::Planner& planner, int copies, const std::string& where) {
  const double bytes = static_cast<double>(planner.working_set_bytes()) * std::max(1, copies);
  check_memory(fmt::format("{} with these parameters ({}{})", planner.name(), where,
                           copies > 1 ? fmt::format(", {} copies, one per thread", copies) : std::string()),
               bytes);
}

}  // namespace slgp::app
