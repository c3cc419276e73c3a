#include "slgp/engine/planner/threshold_file.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::planner {
namespace {

std::string hash_field(const nlohmann::json& models, const char* key, const std::string& origin) {
  const auto it = models.find(key);
  if (it == models.end() || !it->is_string()) {
    throw Error(fmt::format("{}: \"models\" has no \"{}\" hash; re-run `slgp calibrate`", origin, key));
  }
  return it->get<std::string>();
}

}  // namespace

ThresholdFile parse_threshold_file(std::string_view text, const std::string& origin) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    throw Error(fmt::format("{} is not a calibration file (not a JSON object); re-run `slgp calibrate`", origin));
  }
  ThresholdFile f;
  const auto threshold = j.find("threshold");
  if (threshold == j.end() || !threshold->is_number()) {
    throw Error(fmt::format("{} is not a calibration file (no numeric \"threshold\"); re-run `slgp calibrate`", origin));
  }
  const double tau = threshold->get<double>();
  if (!(tau >= 0.0 && tau <= 1.0)) {
    throw Error(fmt::format("{}: threshold {} is outside [0, 1]; re-run `slgp calibrate`", origin, tau));
  }
  f.threshold = static_cast<float>(tau);
  if (const auto method = j.find("method"); method != j.end() && method->is_string()) f.method = method->get<std::string>();
  if (const auto models = j.find("models"); models != j.end()) {
    if (!models->is_object()) throw Error(fmt::format("{}: \"models\" is not an object; re-run `slgp calibrate`", origin));
    f.models = ModelHashes{hash_field(*models, "world_model", origin), hash_field(*models, "action_decoder", origin),
                           hash_field(*models, "classifier", origin)};
  }
  if (const auto scope = j.find("scope"); scope != j.end() && !scope->is_null()) {
    try {
      f.scope = threshold_scope_text(*scope);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {}; re-run `slgp calibrate`", origin, e.what()));
    }
  }
  return f;
}

nlohmann::ordered_json map_scope(const std::string& map_name, uint64_t map_hash) {
  return {{"kind", "map"}, {"map", map_name}, {"hash", fmt::format("xxh3:{:016x}", map_hash)}};
}

nlohmann::ordered_json generated_maps_scope(const std::vector<std::string>& map_names) {
  return {{"kind", "generated maps"}, {"count", map_names.size()}, {"maps", map_names}};
}

std::string threshold_scope_text(const nlohmann::json& scope) {
  const std::string kind = scope.is_object() && scope.value("kind", nlohmann::json()).is_string()
                               ? scope["kind"].get<std::string>()
                               : std::string();
  if (kind == "map" && scope.value("map", nlohmann::json()).is_string()) {
    return fmt::format("certified on the map '{}'", scope["map"].get<std::string>());
  }
  if (kind == "generated maps" && scope.value("count", nlohmann::json()).is_number_unsigned()) {
    return fmt::format("certified over {} maps drawn from the generator (`slgp maps generate`): a hand-written map is "
                       "covered only as far as it resembles them",
                       scope["count"].get<uint64_t>());
  }
  throw Error("its \"scope\" is neither {\"kind\": \"map\", \"map\": NAME} nor {\"kind\": \"generated maps\", \"count\": N}");
}

ThresholdFile read_threshold_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot read {}; re-run `slgp calibrate`", path));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_threshold_file(text, path);
}

std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot read {} to hash it", path));
  StreamingChecksum sum;
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof buffer);
    sum.update(buffer, static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw Error(fmt::format("cannot read {} to hash it", path));
  return fmt::format("xxh3:{:016x}", sum.digest());
}

nlohmann::ordered_json to_json(const ModelHashes& h) {
  return {{"world_model", h.world_model}, {"action_decoder", h.action_decoder}, {"classifier", h.classifier}};
}

std::optional<std::string> threshold_mismatch(const ThresholdFile& file, const std::string& path,
                                              const ModelHashes& loaded) {
  if (!file.models) {
    return fmt::format("{} does not say which models it was certified with (written before thresholds recorded "
                       "them)",
                       path);
  }
  struct Part {
    const char* name;
    const std::string& certified;
    const std::string& now;
  };
  const Part parts[] = {{"classifier", file.models->classifier, loaded.classifier},
                        {"world model", file.models->world_model, loaded.world_model},
                        {"action decoder", file.models->action_decoder, loaded.action_decoder}};
  std::vector<std::string> differ;
  for (const Part& part : parts) {
    if (part.certified != part.now) differ.push_back(fmt::format("{} ({} there, {} loaded)", part.name, part.certified, part.now));
  }
  if (differ.empty()) return std::nullopt;
  return fmt::format("τ in {} was certified for another {}", path, fmt::join(differ, " and "));
}

}  // namespace slgp::planner
