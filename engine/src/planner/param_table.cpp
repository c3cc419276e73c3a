#include "slgp/engine/planner/param_table.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <type_traits>

#include <fmt/ranges.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"

namespace slgp::planner {

const char* elite_mode_name(EliteMode mode) {
  switch (mode) {
    case EliteMode::kSoft: return "soft";
    case EliteMode::kHard: return "hard";
    case EliteMode::kHybrid: return "hybrid";
  }
  return "?";
}

void ParamTable::add(std::string name, float* field, double min, double max, std::string help) {
  entries_.push_back({std::move(name), field, min, max, std::move(help)});
}
void ParamTable::add(std::string name, int* field, int min, int max, std::string help) {
  entries_.push_back({std::move(name), field, static_cast<double>(min), static_cast<double>(max), std::move(help)});
}
void ParamTable::add(std::string name, bool* field, std::string help) {
  entries_.push_back({std::move(name), field, 0, 1, std::move(help)});
}
const char* precision_name(Precision precision) { return precision == Precision::kBf16 ? "bf16" : "fp32"; }

void ParamTable::add(std::string name, Precision* field, std::string help) {
  entries_.push_back({std::move(name), field, 0, 0, std::move(help)});
}

void ParamTable::add(std::string name, EliteMode* field, std::string help) {
  entries_.push_back({std::move(name), field, 0, 2, std::move(help)});
}

const ParamEntry* ParamTable::find(const std::string& name) const {
  for (const ParamEntry& e : entries_) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::vector<std::string> ParamTable::names() const {
  std::vector<std::string> out;
  for (const ParamEntry& e : entries_) out.push_back(e.name);
  return out;
}

namespace {

std::string range_text(const ParamEntry& e) {
  return std::visit(
      [&](auto* field) -> std::string {
        using T = std::remove_pointer_t<decltype(field)>;
        if constexpr (std::is_same_v<T, bool>) {
          return "true|false";
        } else if constexpr (std::is_same_v<T, EliteMode>) {
          return "soft|hard|hybrid";
        } else if constexpr (std::is_same_v<T, Precision>) {
          return "fp32|bf16";
        } else if constexpr (std::is_same_v<T, int>) {
          return fmt::format("{}..{}", e.min, e.max);
        } else {
          return fmt::format("[{}, {}]", e.min, e.max);
        }
      },
      e.field);
}

double parse_number(const std::string& name, const std::string& value) {
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(v)) {
    throw Error(fmt::format("parameter {}: '{}' is not a number", name, value));
  }
  return v;
}

}  // namespace

void ParamTable::set(const std::string& name, const std::string& value) {
  const ParamEntry* e = find(name);
  if (!e) {
    throw Error(fmt::format("unknown parameter '{}'; known: {}", name, fmt::join(names(), ", ")));
  }
  std::visit(
      [&](auto* field) {
        using T = std::remove_pointer_t<decltype(field)>;
        if constexpr (std::is_same_v<T, bool>) {
          if (value == "true" || value == "1" || value == "on") {
            *field = true;
          } else if (value == "false" || value == "0" || value == "off") {
            *field = false;
          } else {
            throw Error(fmt::format("parameter {} is true or false, not '{}'", name, value));
          }
        } else if constexpr (std::is_same_v<T, EliteMode>) {
          if (value == "soft") {
            *field = EliteMode::kSoft;
          } else if (value == "hard") {
            *field = EliteMode::kHard;
          } else if (value == "hybrid") {
            *field = EliteMode::kHybrid;
          } else {
            throw Error(fmt::format("parameter {} is soft, hard or hybrid, not '{}'", name, value));
          }
        } else if constexpr (std::is_same_v<T, Precision>) {
          if (value == "fp32") {
            *field = Precision::kFp32;
          } else if (value == "bf16") {
            *field = Precision::kBf16;
          } else {
            throw Error(fmt::format("parameter {} is fp32 or bf16, not '{}'", name, value));
          }
        } else {
          const double v = parse_number(name, value);
          if (v < e->min || v > e->max) {
            throw Error(fmt::format("parameter {} = {} is out of range {}", name, value, range_text(*e)));
          }
          if constexpr (std::is_same_v<T, int>) {
            if (v != std::floor(v)) throw Error(fmt::format("parameter {} is a whole number, not {}", name, value));
            *field = static_cast<int>(v);
          } else {
            *field = static_cast<float>(v);
          }
        }
      },
      e->field);
}

void ParamTable::set_assignment(const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw Error(fmt::format("expected key=value, got '{}'", assignment));
  }
  set(assignment.substr(0, eq), assignment.substr(eq + 1));
}

std::string ParamTable::get(const std::string& name) const {
  const ParamEntry* e = find(name);
  if (!e) throw Error(fmt::format("unknown parameter '{}'", name));
  return std::visit(
      [](auto* field) -> std::string {
        using T = std::remove_pointer_t<decltype(field)>;
        if constexpr (std::is_same_v<T, bool>) {
          return *field ? "true" : "false";
        } else if constexpr (std::is_same_v<T, EliteMode>) {
          return elite_mode_name(*field);
        } else if constexpr (std::is_same_v<T, Precision>) {
          return precision_name(*field);
        } else if constexpr (std::is_same_v<T, int>) {
          return std::to_string(*field);
        } else {
          return fmt::format("{:g}", *field);
        }
      },
      e->field);
}

nlohmann::json ParamTable::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const ParamEntry& e : entries_) {
    std::visit(
        [&](auto* field) {
          using T = std::remove_pointer_t<decltype(field)>;
          if constexpr (std::is_same_v<T, EliteMode>) {
            j[e.name] = elite_mode_name(*field);
          } else if constexpr (std::is_same_v<T, Precision>) {
            j[e.name] = precision_name(*field);
          } else {
            j[e.name] = *field;
          }
        },
        e.field);
  }
  return j;
}

std::string ParamTable::describe() const {
  size_t name_width = 0, value_width = 0, range_width = 0;
  for (const ParamEntry& e : entries_) {
    name_width = std::max(name_width, e.name.size());
    value_width = std::max(value_width, get(e.name).size());
    range_width = std::max(range_width, range_text(e).size());
  }
  std::string out;
  for (const ParamEntry& e : entries_) {
    out += fmt::format("  {:<{}} {:>{}}  {:<{}} {}\n", e.name, name_width, get(e.name), value_width, range_text(e),
                       range_width, e.help);
  }
  return out;
}

}  // namespace slgp::planner
