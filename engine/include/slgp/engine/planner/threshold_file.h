// A calibration's threshold.json: the certified τ, the objective it was
// certified for, and the hashes of the checkpoints it was certified with, so a
// threshold is never applied to other models (issue 15). Parsing is separate
// from reading the file so the format can be fuzzed.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace slgp::planner {

// The format's version; files written before models were recorded have none (1).
inline constexpr int kThresholdFileVersion = 2;

// Content hashes ("xxh3:" and 16 hex digits) of the checkpoints a τ belongs to.
struct ModelHashes {
  std::string world_model;     // wm/world_model.ckpt
  std::string action_decoder;  // wm/action_decoder.ckpt
  std::string classifier;      // clf/safety_classifier.ckpt
  bool operator==(const ModelHashes&) const = default;
};

struct ThresholdFile {
  float threshold = 0;
  std::string method;               // the objective τ was certified for ("slgp", "slgp_paper", ...)
  std::optional<ModelHashes> models;  // absent in version-1 files
  // What τ was certified over, in words (threshold_scope_text); files from
  // before issue 31 were certified on their run's one map.
  std::string scope = "certified on the map of its run";
};

// The "scope" entry of a threshold.json: episodes on one map, or on maps
// drawn from the generator.
nlohmann::ordered_json map_scope(const std::string& map_name, uint64_t map_hash);
nlohmann::ordered_json generated_maps_scope(const std::vector<std::string>& map_names);
// "certified on the map 'colordoor'", "certified over 48 generated maps (...)".
// Throws slgp::Error for a malformed entry.
std::string threshold_scope_text(const nlohmann::json& scope);

// Parses the text of a threshold.json; `origin` names it in errors. Throws
// slgp::Error for anything but a JSON object with a threshold in [0, 1].
ThresholdFile parse_threshold_file(std::string_view text, const std::string& origin);
ThresholdFile read_threshold_file(const std::string& path);

// "xxh3:0123456789abcdef" of a file's bytes; throws slgp::Error if it cannot be read.
std::string file_hash(const std::string& path);
nlohmann::ordered_json to_json(const ModelHashes& h);

// Why τ of `file` (read from `path`) may not be used with models of hashes
// `loaded`, or nothing if it may. The text names the checkpoint that differs.
std::optional<std::string> threshold_mismatch(const ThresholdFile& file, const std::string& path,
                                              const ModelHashes& loaded);

}  // namespace slgp::planner
