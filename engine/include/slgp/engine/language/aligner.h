// The prototypical language aligner g_ψ (paper §4.1, Eqs. 2–3): an MLP from
// the hashed encoder's features to a position signature μ_ℓ ∈ R^walls (the
// door-crossing x at each wall of the maze, bottom first), trained with the
// InfoNCE loss with squared L2 distance against route centroids from
// demonstrations, and the matcher on top of it: distances and probabilities
// for every route, the matched route and its lateral targets, or a rejection
// with its reason (lexical checks first, then the distance to the nearest
// prototype and its agreement with the colours named). A one-door
// instruction constrains one wall: a second head of g_ψ (logits over the
// walls, trained with cross-entropy) says which, and the instruction matches
// every route through that door, leaving the other walls' targets unset
// (NaN), so the planner steers to the goal there. An aligner belongs to the
// map it was trained on (its checkpoint records it).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/language/corpus.h"
#include "slgp/engine/language/demonstrations.h"
#include "slgp/engine/language/encoder.h"
#include "slgp/engine/language/route_constraints.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/models/training_loop.h"
#include "slgp/engine/nn/mlp.h"

namespace slgp::language {

inline constexpr const char* kAlignerKind = "language_aligner";

struct AlignerConfig {
  int hidden = 32;           // hidden units per layer
  int hidden_layers = 2;     // hidden layers of g_ψ (Linear, LayerNorm, ReLU each)
  float temperature = 4.0f;  // τ_c of Eq. 3, in cells²
  // The three below are in cells; 0 takes them from the maze (fit_to_maze).
  float match_radius = 0;      // largest accepted ‖μ_ℓ − c^r‖: 5/12 of the door spacing (ColorDoor: 2.5 of 6),
                               // so every other prototype is at least 7/12 of the spacing away
  float signature_center = 0;  // g_ψ outputs (μ − center) / scale: the mean door centre ...
  float signature_scale = 0;   // ... and the smallest spacing between neighbouring doors of a wall
  // A one-door instruction is refused (ambiguous_wall) when the wall head gives
  // no wall at least this probability; 0 in checkpoints from before the rule.
  float min_wall_probability = 0.8f;

  bool operator==(const AlignerConfig&) const = default;
};
// The configuration with its zero fields taken from the maze's doors.
AlignerConfig fit_to_maze(AlignerConfig config, const maze::Maze& maze);
nlohmann::json to_json(const AlignerConfig& config);
AlignerConfig aligner_config_from_json(const nlohmann::json& json);

// Prototypical InfoNCE with squared L2 distance (Eq. 3), mean over the n
// columns: loss = mean_i [ ‖μ_i − c_{y_i}‖² / τ + log Σ_r exp(−‖μ_i − c_r‖² / τ) ].
// WRITES grad (d, n) = (2 / (τ n)) (Σ_r p_ir c_r − c_{y_i}). mu (d, n),
// prototypes (d, R), target: n indices in [0, R). d is the wall count for
// whole-route instructions and 1 (the named wall's coordinate) for one-door ones.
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
  float distance = 0;     // ‖μ_ℓ − c^r‖ (one door at wall w: |μ_w − c^r_w|), cells
  float probability = 0;  // softmax of −distance² / τ_c over the routes
};

struct Match {
  std::string instruction;  // printable_text() of the input
  Analysis analysis;
  bool accepted = false;
  Rejection rejection = Rejection::kNone;
  std::string reason;  // why it was rejected (empty when accepted)
  bool one_door = false;
  int wall = -1;                    // one-door: the wall it names (the wall head's choice, or A)
  bool names_wall = false;          // one-door: a wall marker is typed, so the wall head picks the wall
  bool has_signature = false;       // false when the text had no words to encode
  std::vector<float> signature;     // μ_ℓ = g_ψ(e_ℓ), one coordinate per wall
  std::vector<float> wall_probability;  // one-door: the wall head's softmax (empty without a head)
  std::vector<RouteScore> scores;   // every route by id (empty without a signature)
  std::vector<int> routes;          // matched: 1 route, or every route through the one door
  // The door x per wall for the planner (SPEC §4): the matched prototype c^r
  // (one door: that wall's door prototype, NaN at the others), not μ_ℓ itself.
  // For a set of routes that fixes some walls and leaves others entirely
  // free, those walls NaN; for any other set, the chosen route's.
  std::optional<std::vector<float>> lateral_targets;
  // Constraints (route_constraints.h): the grammar read the instruction, and
  // `routes` is every route it allows; `constraints` says each in words.
  bool constrained = false;
  std::vector<std::string> constraints;
  int chosen_route = -1;  // the route of the set followed: the shortest to the goal (route field) from the agent

  // Routes sorted by distance, nearest first (the candidates shown on rejection).
  std::vector<RouteScore> nearest(size_t count) const;
};
nlohmann::ordered_json to_json(const Match& match, const maze::Maze& maze);

class Aligner {
 public:
  Aligner() = default;
  // Prototypes: (walls, routes) centroids, column r = route r. `wall_head`
  // adds the one-door wall logits (aligners from before maps have none: their
  // one-door instructions name wall A). Throws slgp::Error on bad shapes or configs.
  Aligner(const EncoderConfig& encoder, Lexicon lexicon, const AlignerConfig& config, nn::Matrix centroids,
          const maze::Maze& maze, bool wall_head = true);

  void init(Rng& rng);
  const HashedEncoder& encoder() const { return encoder_; }
  const AlignerConfig& config() const { return config_; }
  const maze::Maze& maze() const { return maze_; }
  const nn::Matrix& centroids() const { return centroids_; }
  int walls() const { return static_cast<int>(centroids_.rows()); }
  bool has_wall_head() const { return wall_head_; }
  // Wall w's door prototypes (1, doors), by slot: the mean crossing x of the routes through each door.
  const nn::Matrix& wall_prototypes(int wall) const { return wall_prototypes_[static_cast<size_t>(wall)]; }
  nn::Mlp& net() { return net_; }
  const nn::Mlp& net() const { return net_; }

  // μ (walls, n) and, with a wall head, its logits (walls, n) for features
  // (dimension, n). Not thread-safe (shared workspace).
  void project(nn::MatrixRef mu, const nn::ConstMatrixRef& features);
  // g_ψ's raw output → μ (the affine output scaling of its first `walls` rows).
  void output_to_signature(nn::MatrixRef mu, const nn::ConstMatrixRef& output) const;
  float signature_scale() const { return config_.signature_scale; }

  // The full match of one instruction; never throws on any byte string.
  // `context` places the agent for "the door nearest to me" (default: the
  // map's start, the first wall ahead).
  Match match(std::string_view instruction, const ReadingContext& context = {});

  // The checkpoint carries everything needed to encode and match: the
  // encoder configuration, the lexicon, the aligner configuration, the
  // centroids, the network, the map and `extra` metadata (training, corpus).
  void save_file(const std::string& path, const nlohmann::json& extra) const;
  // Refuses an aligner trained on another map than `maze`, saying which.
  static Aligner load_file(const std::string& path, const maze::Maze& maze = maze::bundled_colordoor());
  // The metadata saved beside the weights (training info, corpus, ...).
  const nlohmann::json& metadata() const { return metadata_; }

 private:
  Match match_words(std::string_view instruction);  // the aligner alone, without the constraint grammar
  Match match_constrained(std::string_view instruction, Analysis analysis, const ConstraintReading& reading,
                          const ReadingContext& context);
  void match_one_door(Match& m, const RouteScore& best) const;
  void match_route(Match& m, const RouteScore& best) const;

  HashedEncoder encoder_;
  AlignerConfig config_;
  maze::Maze maze_;
  nn::Matrix centroids_;  // (walls, routes)
  std::vector<nn::Matrix> wall_prototypes_;  // per wall (1, doors), from centroids_
  bool wall_head_ = false;
  nn::Mlp net_;
  nlohmann::json metadata_ = nlohmann::json::object();
  Lexicon constraint_lexicon_;  // the encoder's lexicon with the constraint grammar's words
  nn::Matrix features_;  // (dimension, 1) scratch for match()
  nn::Matrix output_;    // (outputs, 1) scratch for match()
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
  int correct = 0;  // accepted with the right route (one-door: the right door at the right wall)
  int wrong = 0;    // accepted with another route
  int rejected = 0;
  double accuracy = 0;                                        // correct / instructions
  double mean_distance = 0, max_distance = 0;                 // distance to the true prototype, accepted ones
  std::map<std::string, int> rejections;                      // reason code -> count
  std::vector<std::pair<std::string, std::string>> failures;  // (text, what happened), the first few
  // Per template id (instructions): {instructions, correct}, to find the sentence structures that fail.
  std::map<int, std::pair<int, int>> by_template;
};
nlohmann::ordered_json to_json(const MatchMetrics& metrics);
MatchMetrics evaluate_matches(Aligner& aligner, const std::vector<Instruction>& instructions, const std::string& name);
// Negatives: `correct` counts those rejected for the expected reason; `wrong` those accepted.
MatchMetrics evaluate_rejections(Aligner& aligner, const std::vector<NegativeInstruction>& negatives);

struct AlignerTrainingResult {
  models::TrainingHistory history;
  AlignerConfig config;  // fitted to the maze
  Prototypes prototypes;
  std::vector<MatchMetrics> metrics;  // train, validation, heldout, heldout_typos, negatives
  ConstraintMetrics constraints;      // held-out constraint instructions (route_constraints.h)
  int train_instructions = 0, validation_instructions = 0;
};

// Draws the corpus on the maze, computes prototypes from demonstrations on
// it, trains g_ψ with early stopping and writes the best aligner to
// `best_path` (with the corpus, the map and `provenance` in its metadata),
// then measures it. `lexicon` is made the maze's (Lexicon::for_maze).
AlignerTrainingResult train_aligner(const Corpus& corpus, const Lexicon& lexicon, const EncoderConfig& encoder,
                                    const AlignerConfig& config, const AlignerTrainConfig& train,
                                    const std::string& best_path, const nlohmann::json& provenance,
                                    const models::EpochFn& on_epoch, const CancelToken* cancel,
                                    const maze::Maze& maze = maze::bundled_colordoor());

// The doors of a match in words: "route 5: the blue door at wall A (x 9.5),
// then the red door at wall B (x 3.5)", or the one-door form naming the door
// and how many routes pass it; empty for a rejection.
std::string describe_matched_routes(const Match& match, const maze::Maze& maze);

}  // namespace slgp::language
