// Small text helpers of the explorer's commands, shared by the interpreter's
// files (explorer_session.cpp, explorer_session_output.cpp).
#pragma once

#include <cctype>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::explorer {

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A whole-string integer in [lo, hi]; throws slgp::Error naming `what`.
inline int parse_int(const std::string& text, int lo, int hi, const std::string& what) {
  size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty()) throw Error(fmt::format("{} must be a whole number (got '{}')", what, text));
  if (value < lo || value > hi) throw Error(fmt::format("{} must be in [{}, {}] (got {})", what, lo, hi, value));
  return static_cast<int>(value);
}

// Whether `path` ends in `suffix` (any case), with something before it.
inline bool ends_with(const std::string& path, const std::string& suffix) {
  return path.size() > suffix.size() && lower(path.substr(path.size() - suffix.size())) == suffix;
}

// "WIDTHxHEIGHT" (e.g. 640x480) as two whole numbers, nothing before or after;
// nullopt when the text is not of that form (the caller checks the range).
inline std::optional<std::pair<int, int>> parse_width_by_height(const std::string& text) {
  int width = 0, height = 0;
  char x = 0, extra = 0;
  if (text.empty() || !std::isdigit(static_cast<unsigned char>(text[0])) ||
      std::sscanf(text.c_str(), "%d%c%d%c", &width, &x, &height, &extra) != 3 || (x != 'x' && x != 'X')) {
    return std::nullopt;
  }
  return std::pair{width, height};
}

}  // namespace slgp::explorer
