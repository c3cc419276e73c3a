// Fuzz target: the calibration threshold reader — planner::parse_threshold_file
// (threshold_file.h) and the model-binding check on what it returns
// (threshold_mismatch). Without that header, the fields the older
// planning_models.cpp read_threshold takes from the JSON, read the same way.
//
// Input: the text of a threshold.json.
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "fuzz_util.h"

#ifdef SLGP_HAVE_THRESHOLD_FILE
#include "slgp/engine/planner/threshold_file.h"
#endif

namespace {

using namespace slgp;

#ifdef SLGP_HAVE_THRESHOLD_FILE

void check(std::string_view text) {
  const planner::ThresholdFile file = planner::parse_threshold_file(text, "threshold.json");
  fuzz::require(file.threshold >= 0.0f && file.threshold <= 1.0f, "an accepted threshold lies in [0, 1]");
  const planner::ModelHashes other{"xxh3:0000000000000000", "xxh3:0000000000000001", "xxh3:0000000000000002"};
  const auto mismatch = planner::threshold_mismatch(file, "threshold.json", other);
  if (file.models) {
    (void)planner::to_json(*file.models).dump();
    fuzz::require(!planner::threshold_mismatch(file, "threshold.json", *file.models),
                  "a threshold matches the hashes it records");
    fuzz::require(mismatch.has_value() == !(*file.models == other), "a threshold refuses other hashes");
  } else {
    fuzz::require(mismatch.has_value(), "a threshold without recorded models is never silently accepted");
  }
}

#else

// planning_models.cpp read_threshold(): parse, "threshold" as a float in [0, 1].
void check(std::string_view text) {
  float threshold = 0;
  try {
    threshold = nlohmann::json::parse(text).at("threshold").get<float>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("not a valid calibration file: ") + e.what());
  }
  if (!(threshold >= 0.0f && threshold <= 1.0f)) throw Error("threshold outside [0, 1]");
}

#endif

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* input, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(input), size);
  fuzz::expect_only_product_errors([&] { check(text); });
  return 0;
}
