// The prototypical language aligner g_ψ (paper §4.1, Eqs. 2–3): an MLP from
// the hashed encoder's features to a position signature μ_ℓ ∈ R² (the
// door-crossing x at wall A and at wall B), trained with the InfoNCE loss
// with squared L2 distance against route centroids from demonstrations, and
// the matcher on top of it: distances and probabilities for all 9 routes,
// the matched route and its lateral targets, or a rejection with its reason
// (lexical checks first, then the distance to the nearest prototype and its
// agreement with the colours named). One-door instructions constrain wall A
// only: they match the three routes through that door and leave the wall-B
// target unset (NaN), so the planner steers to the goal after wall A.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/colordoor.h"
#include "slgp/engine/language/corpus.h"
#include "slgp/engine/language/demonstrations.h"
#include "slgp/engine/language/encoder.h"
#include "slgp/engine/models/training_loop.h"
#include "slgp/engine/nn/mlp.h"

namespace slgp::language {

inline constexpr const char* kAlignerKind = "language_aligner";

struct AlignerConfig {
  int hidden = 32;                // hidden units per layer
  int hidden_layers = 2;          // hidden layers of g_ψ (Linear, LayerNorm, ReLU each)
  float temperature = 4.0f;       // τ_c of Eq. 3, in cells²
  float match_radius = 2.5f;      // largest accepted ‖μ_ℓ − c^r‖ (cells): under half the door spacing (6),
                                  // so every other prototype is at least 3.5 cells away
  float signature_center = 9.5f;  // g_ψ outputs (μ − center) / scale: the middle door ...
  float signature_scale = 6.0f;   // ... and the spacing between doors

  bool operator==(const AlignerConfig&) const = default;
};
nlohmann::json to_json(const AlignerConfig& config);
AlignerConfig aligner_config_from_json(const nlohmann::json& json);

// Prototypical InfoNCE with squared L2 distance (Eq. 3), mean over the n
// columns: loss = mean_i [ ‖μ_i − c_{y_i}‖² / τ + log Σ_r exp(−‖μ_i − c_r‖² / τ) ].
// WRITES grad (d, n) = (2 / (τ n)) (Σ_r p_ir c_r − c_{y_i}). mu (d, n),
// prototypes (d, R), target: n indices in [0, R). d is 2 for two-door
// instructions and 1 (the wall-A coordinate) for one-door ones.
float prototypical_infonce_loss(nn::MatrixRef grad, const nn::ConstMatrixRef& mu, const nn::ConstMatrixRef& prototypes,
                                const std::vector<int>& target, float temperature);

// The anchor term added to Eq. 3 during training: mean over the n columns of
// ‖μ_i − c_{y_i}‖². Eq. 3 alone is minimised by pushing μ away from every
// other prototype, so an outer route's μ drifts out of its door (into the
// wall); the anchor keeps μ_ℓ on its prototype, where it can serve as the
// planner's lateral target. WRITES grad (d, n) = 2 (μ_i − c_{y_i}) / n.
float prototype_anchor_loss(nn::MatrixRef grad, const nn::ConstMatrixRef& mu, const nn::ConstMatrixRef& prototypes,
                            const std::vector<int>& target);

struct RouteScore {
  int route = 0;
  float distance = 0;     // ‖μ_ℓ − c^r‖ (one-door: |μ_A − c^r_A|), cells
  float probability = 0;  // softmax of −distance² / τ_c over the 9 routes
};

struct Match {
  std::string instruction;  // printable_text() of the input
  Analysis analysis;
  bool accepted = false;
  Rejection rejection = Rejection::kNone;
  std::string reason;  // why it was rejected (empty when accepted)
  bool one_door = false;
  bool has_signature = false;        // false when the text had no words to encode
  std::array<float, 2> signature{};  // μ_ℓ = g_ψ(e_ℓ)
  std::vector<RouteScore> scores;    // all 9 routes by id (empty without a signature)
  std::vector<int> routes;           // matched: 1 route, or the 3 sharing the wall-A door
  // Door-A x and door-B x for the planner (SPEC §4): the matched prototype
  // c^r (one door: the wall-A prototype, and NaN at B), not μ_ℓ itself.
  std::optional<std::array<float, 2>> lateral_targets;

  // Routes sorted by distance, nearest first (the candidates shown on rejection).
  std::vector<RouteScore> nearest(size_t count) const;
};
nlohmann::ordered_json to_json(const Match& match);

class Aligner {
 public:
  Aligner() = default;
  // Prototypes: (2, 9) centroids, column r = route r. Throws slgp::Error on bad shapes or configs.
  Aligner(const EncoderConfig& encoder, Lexicon lexicon, const AlignerConfig& config, nn::Matrix centroids);

  void init(Rng& rng);
  const HashedEncoder& encoder() const { return encoder_; }
  const AlignerConfig& config() const { return config_; }
  const nn::Matrix& centroids() const { return centroids_; }
  // The wall-A prototypes (1, 3): door colour k's mean crossing x over its three routes.
  nn::Matrix wall_a_prototypes() const;
  nn::Mlp& net() { return net_; }
  const nn::Mlp& net() const { return net_; }

  // μ (2, n) for features (dimension, n). Not thread-safe (shared workspace).
  void project(nn::MatrixRef mu, const nn::ConstMatrixRef& features);
  // g_ψ's raw output → μ and its gradient back (the affine output scaling).
  void output_to_signature(nn::MatrixRef mu, const nn::ConstMatrixRef& output) const;
  float signature_scale() const { return config_.signature_scale; }

  // The full match of one instruction; never throws on any byte string.
  Match match(std::string_view instruction);

  // The checkpoint carries everything needed to encode and match: the
  // encoder configuration, the lexicon, the aligner configuration, the
  // centroids, the network and `extra` metadata (training, corpus).
  void save_file(const std::string& path, const nlohmann::json& extra) const;
  static Aligner load_file(const std::string& path);
  // The metadata saved beside the weights (training info, corpus, ...).
  const nlohmann::json& metadata() const { return metadata_; }

 private:
  HashedEncoder encoder_;
  AlignerConfig config_;
  nn::Matrix centroids_;  // (2, 9)
  nn::Mlp net_;
  nlohmann::json metadata_ = nlohmann::json::object();
  nn::Matrix features_;  // (dimension, 1) scratch for match()
  nn::Matrix output_;    // (2, 1) scratch for match()
};

// The corpus saved in an aligner checkpoint (train-lang stores it), or
// nullopt for a checkpoint without one.
std::optional<Corpus> corpus_of(const Aligner& aligner);

struct AlignerTrainConfig {
  int epochs = 300;               // maximum epochs
  int patience = 30;              // early stopping on the validation loss
  int batch = 64;                 // mini-batch size
  double learning_rate = 1e-3;    // Adam step size
  float anchor_weight = 1.0f;     // weight of prototype_anchor_loss added to Eq. 3 (0: Eq. 3 alone)
  uint64_t seed = 0;              // corpus draws, demonstrations, initialisation and shuffling
  int train_draws = 16;           // realisations per train template and target
  int validation_draws = 3;       // realisations per train template and target (other seed), for early stopping
  int heldout_draws = 8;          // realisations per held-out template and target, for the metrics
  double typo_probability = 0.3;  // chance that an instruction gets typos (train, validation, held-out)
  int negatives_per_kind = 40;    // rejection checks per kind in the metrics
  DemonstrationConfig demonstrations;
};
nlohmann::json to_json(const AlignerTrainConfig& config);

// How the matcher does on one set of instructions.
struct MatchMetrics {
  std::string name;
  int instructions = 0;
  int correct = 0;  // accepted with the right route (one-door: the right wall-A door)
  int wrong = 0;    // accepted with another route
  int rejected = 0;
  double accuracy = 0;                                        // correct / instructions
  double mean_distance = 0, max_distance = 0;                 // distance to the true prototype, accepted ones
  std::map<std::string, int> rejections;                      // reason code -> count
  std::vector<std::pair<std::string, std::string>> failures;  // (text, what happened), the first few
};
nlohmann::ordered_json to_json(const MatchMetrics& metrics);
MatchMetrics evaluate_matches(Aligner& aligner, const std::vector<Instruction>& instructions, const std::string& name);
// Negatives: `correct` counts those rejected for the expected reason; `wrong` those accepted.
MatchMetrics evaluate_rejections(Aligner& aligner, const std::vector<NegativeInstruction>& negatives);

struct AlignerTrainingResult {
  models::TrainingHistory history;
  Prototypes prototypes;
  std::vector<MatchMetrics> metrics;  // train, validation, heldout, heldout_typos, negatives
  int train_instructions = 0, validation_instructions = 0;
};

// Draws the corpus, computes prototypes from demonstrations, trains g_ψ with
// early stopping and writes the best aligner to `best_path` (with the corpus
// and `provenance` in its metadata), then measures it.
AlignerTrainingResult train_aligner(const Corpus& corpus, const Lexicon& lexicon, const EncoderConfig& encoder,
                                    const AlignerConfig& config, const AlignerTrainConfig& train,
                                    const std::string& best_path, const nlohmann::json& provenance,
                                    const models::EpochFn& on_epoch, const CancelToken* cancel);

// The doors of a match in words: "route 5: the blue door at wall A (x 9.5),
// then the red door at wall B (x 3.5)", or the one-door form listing the
// three routes; empty for a rejection.
std::string describe_matched_routes(const Match& match);

}  // namespace slgp::language
