// Whole numbers read from JSON metadata (checkpoints, training state):
// nlohmann's get<int>() converts a float such as 4e20 with a cast whose result
// is undefined outside int's range (found by fuzz/checkpoint_fuzz.cpp), so
// metadata integers go through this check instead.
#pragma once

#include <cstdint>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"

namespace slgp {

// The value as an int when it is a JSON integer in [0, int max]; otherwise
// slgp::Error naming `what`.
inline int json_count(const nlohmann::json& value, const char* what) {
  if (value.is_number_unsigned() && value.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<int>::max())) {
    return static_cast<int>(value.get<uint64_t>());
  }
  if (value.is_number_integer() && !value.is_number_unsigned()) {
    const int64_t v = value.get<int64_t>();
    if (v >= 0 && v <= std::numeric_limits<int>::max()) return static_cast<int>(v);
  }
  throw Error(fmt::format("'{}' must be a whole number from 0 to {} (got {})", what, std::numeric_limits<int>::max(),
                          value.dump()));
}

}  // namespace slgp
