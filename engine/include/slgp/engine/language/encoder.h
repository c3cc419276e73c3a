// The bundled hashed bag-of-words encoder e_ℓ (SPEC §6; the paper uses
// Sentence-BERT). Feature strings of an analysed instruction — words, word
// bigrams, and order-carrying features of its skeleton (the colours and
// markers in the order typed: their positions, bigrams, trigrams, the whole
// skeleton, each colour mention with its neighbouring markers, and the
// binding of a colour to the marker beside it or across its door noun) — are
// hashed with XXH3 into `dimension` signed buckets, summed and L2-normalised.
// Deterministic and platform-independent; no learned weights. The feature
// design and its reasons are in docs/LANGUAGE.md.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/language/instruction_text.h"
#include "slgp/engine/language/lexicon.h"

namespace slgp::language {

struct EncoderConfig {
  int dimension = 2048;             // hashed feature buckets
  uint64_t hash_seed = 0x534C4750;  // XXH3 seed of the feature hash ("SLGP")
  // Bumped whenever the feature strings change (2: the binding features; 3: a colour and the
  // wall marker of its phrase, cw:). Both versions are computed: older aligners still load.
  int features_version = 3;
  float word_weight = 0.5f;         // weight of word unigrams and bigrams; skeleton features weigh 1
  float binding_weight = 4.0f;      // weight of the binding features (cl:, cr:, cd:): a colour and its marker
  float phrase_weight = 16.0f;      // weight of cw: (version 3), a colour and its phrase's wall marker

  bool operator==(const EncoderConfig&) const = default;
};
nlohmann::json to_json(const EncoderConfig& config);
// Throws slgp::Error naming a missing or invalid field.
EncoderConfig encoder_config_from_json(const nlohmann::json& json);

// A feature's bucket and sign.
struct HashedFeature {
  int index = 0;
  float sign = 1;
};
HashedFeature hash_feature(std::string_view feature, const EncoderConfig& config);

class HashedEncoder {
 public:
  HashedEncoder() = default;
  // Throws slgp::Error when dimension < 16.
  HashedEncoder(const EncoderConfig& config, Lexicon lexicon);

  const EncoderConfig& config() const { return config_; }
  const Lexicon& lexicon() const { return lexicon_; }
  int dimension() const { return config_.dimension; }

  Analysis analyze(std::string_view text) const { return analyze_instruction(text, lexicon_); }
  // The feature strings of an analysis, in a fixed order (for docs, tests, `slgp match --explain`).
  std::vector<std::string> feature_strings(const Analysis& analysis) const;
  // features (dimension) = L2-normalised sum of signed hashed features; zero when there are no tokens.
  void encode(Eigen::Ref<Eigen::VectorXf> features, const Analysis& analysis) const;
  Eigen::VectorXf encode(std::string_view text) const;

 private:
  EncoderConfig config_;
  Lexicon lexicon_;
};

}  // namespace slgp::language
