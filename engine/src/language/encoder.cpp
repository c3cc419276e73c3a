#include "slgp/engine/language/encoder.h"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"
#include "slgp/engine/json_number.h"

namespace slgp::language {
namespace {

constexpr int kSkeletonPositions = 8;  // positions beyond this share the last position tag
constexpr const char* kBegin = "^";
constexpr const char* kEnd = "$";
constexpr int kOldestFeaturesVersion = 2;  // the oldest feature strings this build still computes

}  // namespace

nlohmann::json to_json(const EncoderConfig& c) {
  return {{"dimension", c.dimension},
          {"hash_seed", c.hash_seed},
          {"features_version", c.features_version},
          {"word_weight", c.word_weight},
          {"binding_weight", c.binding_weight},
          {"phrase_weight", c.phrase_weight}};
}

EncoderConfig encoder_config_from_json(const nlohmann::json& json) {
  EncoderConfig c;
  try {
    c.dimension = json_count(json.at("dimension"), "dimension");
    c.hash_seed = json.at("hash_seed").get<uint64_t>();
    c.features_version = json_count(json.at("features_version"), "features_version");
    c.word_weight = json.at("word_weight").get<float>();
    c.binding_weight = json.value("binding_weight", EncoderConfig{}.binding_weight);
    c.phrase_weight = json.value("phrase_weight", EncoderConfig{}.phrase_weight);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("encoder configuration: {}", e.what()));
  }
  if (c.features_version < kOldestFeaturesVersion || c.features_version > EncoderConfig{}.features_version) {
    throw Error(
        fmt::format("the encoder features are version {}, this build computes versions {} to {}; retrain the "
                    "aligner with `slgp train-lang`",
                    c.features_version, kOldestFeaturesVersion, EncoderConfig{}.features_version));
  }
  return c;
}

HashedFeature hash_feature(std::string_view feature, const EncoderConfig& config) {
  const uint64_t h = checksum64(feature.data(), feature.size(), config.hash_seed);
  return {static_cast<int>((h & 0x7FFFFFFFFFFFFFFFull) % static_cast<uint64_t>(config.dimension)),
          (h >> 63) ? -1.0f : 1.0f};
}

HashedEncoder::HashedEncoder(const EncoderConfig& config, Lexicon lexicon)
    : config_(config), lexicon_(std::move(lexicon)) {
  if (config_.dimension < 16)
    throw Error(fmt::format("encoder dimension {} is too small (at least 16)", config_.dimension));
}

std::vector<std::string> HashedEncoder::feature_strings(const Analysis& analysis) const {
  std::vector<std::string> f;
  const std::vector<Token>& tokens = analysis.tokens;
  if (tokens.empty()) return f;
  // Bag of words, and word bigrams (with sentence boundaries) in which a
  // colour is only the class <color>: which colour goes to which wall is
  // carried by the skeleton features below, not by surface n-grams.
  for (const Token& t : tokens) f.push_back("w:" + t.text);
  auto word = [&](size_t i) -> const std::string& {
    static const std::string color = "<color>";
    return tokens[i].word_class == WordClass::kColor ? color : tokens[i].text;
  };
  for (size_t i = 0; i <= tokens.size(); ++i) {
    const std::string& left = i == 0 ? kBegin : word(i - 1);
    const std::string& right = i == tokens.size() ? kEnd : word(i);
    f.push_back("b:" + left + " " + right);
  }
  // The skeleton: colours and markers in the order typed.
  std::vector<std::string> skeleton;
  std::vector<bool> is_color;
  std::vector<size_t> token_of;  // the token of each skeleton entry
  for (size_t i = 0; i < tokens.size(); ++i) {
    const Token& t = tokens[i];
    if (t.word_class == WordClass::kColor || t.word_class == WordClass::kMarker) {
      skeleton.push_back(t.text);
      is_color.push_back(t.word_class == WordClass::kColor);
      token_of.push_back(i);
    }
  }
  // A colour and the marker across a door noun, within one phrase: "the
  // second door is blue" (second>blue), "take the blue door at the third
  // wall" (blue<third). Scanning from the colour, other words are skipped; a
  // colour or a second door noun ends the phrase. Version 2 calls every such
  // pair cd:; version 3 calls a wall marker's pair cw: (weight phrase_weight)
  // and gives that colour no neighbour binding below: in "the red door at the
  // third wall, the blue door at the first wall" blue's left neighbour is the
  // first clause's "third", which "the third door is blue" binds the other way.
  const bool wall_phrases = config_.features_version >= 3;
  std::vector<std::string> phrase_bindings;
  std::vector<bool> bound_to_wall(tokens.size(), false);
  for (size_t i = 0; i < tokens.size(); ++i) {
    if (tokens[i].word_class != WordClass::kColor) continue;
    for (const int step : {-1, 1}) {
      bool door = false;
      for (auto k = static_cast<std::ptrdiff_t>(i) + step; k >= 0 && k < static_cast<std::ptrdiff_t>(tokens.size());
           k += step) {
        const Token& t = tokens[static_cast<size_t>(k)];
        if (t.word_class == WordClass::kColor || (door && t.word_class == WordClass::kDoor)) break;
        if (t.word_class == WordClass::kDoor) door = true;
        if (t.word_class != WordClass::kMarker) continue;
        if (door) {
          const bool wall = wall_phrases && lexicon_.is_wall_marker(t.text);
          const std::string kind = wall ? "cw:" : "cd:";
          phrase_bindings.push_back(step < 0 ? kind + t.text + ">" + tokens[i].text
                                             : kind + tokens[i].text + "<" + t.text);
          bound_to_wall[i] = bound_to_wall[i] || wall;
        }
        break;
      }
    }
  }
  const int n = static_cast<int>(skeleton.size());
  auto at = [&](int i) -> std::string { return i < 0 ? kBegin : (i >= n ? kEnd : skeleton[static_cast<size_t>(i)]); };
  std::string whole;
  for (int i = 0; i < n; ++i) {
    f.push_back(fmt::format("k{}:{}", std::min(i, kSkeletonPositions - 1), skeleton[static_cast<size_t>(i)]));
    whole += (i ? " " : "") + skeleton[static_cast<size_t>(i)];
  }
  for (int i = -1; i < n; ++i) f.push_back("kb:" + at(i) + " " + at(i + 1));
  for (int i = -1; i < n - 1; ++i) f.push_back("kt:" + at(i) + " " + at(i + 1) + " " + at(i + 2));
  f.push_back("ks:" + whole);
  // Each colour mention with its rank among the colours and its skeleton neighbours.
  std::vector<std::string> colors;
  for (int i = 0; i < n; ++i) {
    if (!is_color[static_cast<size_t>(i)]) continue;
    const size_t j = colors.size();
    const std::string& c = skeleton[static_cast<size_t>(i)];
    f.push_back(fmt::format("c{}:{}", j, c));
    f.push_back(fmt::format("c{}<{}:{}", j, at(i - 1), c));
    f.push_back(fmt::format("c{}>{}:{}", j, c, at(i + 1)));
    // The markers next to the colour on either side, whatever the order.
    if (i > 0) f.push_back("ca:" + c + "~" + at(i - 1));
    if (i + 1 < n) f.push_back("ca:" + c + "~" + at(i + 1));
    // ... and on each side, whatever the colour's rank ("the second door is
    // blue" and "take the blue door second" in any clause of any order).
    if (!bound_to_wall[token_of[static_cast<size_t>(i)]]) {
      if (i > 0) f.push_back("cl:" + at(i - 1) + ">" + c);
      if (i + 1 < n) f.push_back("cr:" + c + "<" + at(i + 1));
    }
    colors.push_back(c);
  }
  f.insert(f.end(), phrase_bindings.begin(), phrase_bindings.end());
  f.push_back(fmt::format("cn:{}", colors.size()));
  if (colors.size() >= 2) {
    std::string sequence = "cp:" + colors[0];
    for (size_t k = 1; k < colors.size(); ++k) sequence += " " + colors[k];
    f.push_back(sequence);
  }
  return f;
}

void HashedEncoder::encode(Eigen::Ref<Eigen::VectorXf> features, const Analysis& analysis) const {
  features.setZero();
  for (const std::string& s : feature_strings(analysis)) {
    const HashedFeature h = hash_feature(s, config_);
    const bool lexical = s.starts_with("w:") || s.starts_with("b:");
    const bool binding = s.starts_with("cl:") || s.starts_with("cr:") || s.starts_with("cd:");
    const bool wall_phrase = s.starts_with("cw:");
    features(h.index) += h.sign * (lexical        ? config_.word_weight
                                   : binding     ? config_.binding_weight
                                   : wall_phrase ? config_.phrase_weight
                                                 : 1.0f);
  }
  const float norm = features.norm();
  if (norm > 0) features /= norm;
}

Eigen::VectorXf HashedEncoder::encode(std::string_view text) const {
  Eigen::VectorXf features(config_.dimension);
  encode(features, analyze(text));
  return features;
}

}  // namespace slgp::language
