#include "slgp/engine/language/aligner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/json_number.h"
#include "slgp/engine/models/model_map.h"
#include "slgp/engine/planner/route_field.h"

namespace slgp::language {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr size_t kFailuresKept = 20;
constexpr int kPredictBatch = 256;  // columns per Mlp::predict chunk
// The match radius is kMatchRadiusCells / kMatchRadiusSpacing of the door spacing (ColorDoor: 2.5 cells of 6)
// on a map of two walls, and grows with the square root of the walls: a signature has one coordinate a
// wall, so the same error at each wall lies sqrt(walls / 2) times as far from the prototype in L2.
constexpr float kMatchRadiusCells = 2.5f, kMatchRadiusSpacing = 6.0f;
// Weight of the wall head's cross-entropy (one-door instructions) in the training loss.
constexpr float kWallHeadWeight = 1.0f;
// Train and validation draws of a one-door template's door, in draws of a whole-route one.
constexpr int kOneDoorDrawFactor = 4;

// Seeds of the separate random streams of one training run.
constexpr uint64_t kTrainDrawSalt = 0x7261696E, kValidationDrawSalt = 0x76616C69, kHeldOutDrawSalt = 0x68656C64,
                   kTypoDrawSalt = 0x7479706F, kNegativeSalt = 0x6E656761, kDemoSalt = 0x64656D6F,
                   kInitSalt = 0x696E6974, kConstraintSalt = 0x636F6E73;

// Whether the colours named are the route's doors, in any order.
bool same_colors(const maze::Maze& maze, int route, std::vector<int> named) {
  std::vector<int> doors = maze.route_colors(route);
  std::sort(named.begin(), named.end());
  std::sort(doors.begin(), doors.end());
  return named == doors;
}

std::string colors_text(const maze::Maze& maze, const std::vector<int>& colors) {
  std::string text;
  for (size_t i = 0; i < colors.size(); ++i) {
    if (i > 0) text += i + 1 == colors.size() ? " and " : ", ";
    text += maze.palette()[static_cast<size_t>(colors[i])];
  }
  return text;
}

std::string signature_text(const std::vector<float>& mu) {
  std::string text;
  for (const float x : mu) text += fmt::format("{}{:.2f}", text.empty() ? "" : ", ", x);
  return "(" + text + ")";
}

// Features and targets of a set of instructions, for training.
struct EncodedSet {
  nn::Matrix features;      // (dimension, n)
  std::vector<int> target;  // route (whole route) or the named door's slot (one door)
  std::vector<int> wall;    // -1 (whole route) or the wall a one-door instruction names
  int skipped = 0;          // instructions the lexical checks rejected (a corpus problem)
};

EncodedSet encode_set(const HashedEncoder& encoder, const std::vector<Instruction>& instructions,
                      const maze::Maze& maze) {
  EncodedSet set;
  std::vector<Analysis> analyses;
  for (const Instruction& in : instructions) {
    Analysis a = encoder.analyze(in.text);
    if (a.rejection != Rejection::kNone) {
      ++set.skipped;
      continue;
    }
    set.target.push_back(in.one_door ? maze.slot_with_color(in.wall, in.colors[static_cast<size_t>(in.wall)])
                                     : in.route);
    set.wall.push_back(in.one_door ? in.wall : -1);
    analyses.push_back(std::move(a));
  }
  set.features.resize(encoder.dimension(), static_cast<Eigen::Index>(analyses.size()));
  for (size_t i = 0; i < analyses.size(); ++i)
    encoder.encode(set.features.col(static_cast<Eigen::Index>(i)), analyses[i]);
  return set;
}

// The mixed whole-route / one-door loss of a batch: whole-route columns use
// every coordinate and the route centroids, one-door columns at wall w that
// wall's coordinate and its door prototypes, plus (with a wall head) the
// cross-entropy of the head's wall logits. Writes grad (outputs, n) w.r.t.
// the network output (not μ) and returns the mean loss.
class MixedLoss {
 public:
  explicit MixedLoss(float anchor_weight) : anchor_weight_(anchor_weight) {}

  float operator()(nn::MatrixRef grad_output, const nn::ConstMatrixRef& output, const nn::ConstMatrixRef& mu,
                   const std::vector<int>& target, const std::vector<int>& wall, const Aligner& aligner) {
    const Eigen::Index n = mu.cols();
    const int walls = aligner.walls();
    grad_output.setZero();
    double loss = 0;
    for (int group = -1; group < walls; ++group) {
      columns_.clear();
      for (Eigen::Index i = 0; i < n; ++i) {
        if (wall[static_cast<size_t>(i)] == group) columns_.push_back(i);
      }
      if (columns_.empty()) continue;
      const nn::Matrix& prototypes = group < 0 ? aligner.centroids() : aligner.wall_prototypes(group);
      loss += group_loss(grad_output, mu, target, prototypes, group < 0 ? 0 : group, n, aligner);
    }
    if (aligner.has_wall_head()) loss += wall_head_loss(grad_output, output, wall, walls, n);
    return static_cast<float>(loss / static_cast<double>(n));
  }

 private:
  // Σ over the group's columns of Eq. 3 (+ the anchor) on rows [first_row, first_row + d).
  double group_loss(nn::MatrixRef grad_output, const nn::ConstMatrixRef& mu, const std::vector<int>& target,
                    const nn::Matrix& prototypes, int first_row, Eigen::Index n, const Aligner& aligner) {
    const auto m = static_cast<Eigen::Index>(columns_.size());
    const Eigen::Index d = prototypes.rows();
    mu_.resize(d, m);
    grad_.resize(d, m);
    targets_.resize(columns_.size());
    for (Eigen::Index k = 0; k < m; ++k) {
      mu_.col(k) = mu.block(first_row, columns_[static_cast<size_t>(k)], d, 1);
      targets_[static_cast<size_t>(k)] = target[static_cast<size_t>(columns_[static_cast<size_t>(k)])];
    }
    double loss = prototypical_infonce_loss(grad_, mu_, prototypes, targets_, aligner.config().temperature) *
                  static_cast<double>(m);
    if (anchor_weight_ > 0) {
      anchor_grad_.resize(d, m);
      loss += anchor_weight_ * prototype_anchor_loss(anchor_grad_, mu_, prototypes, targets_) * static_cast<double>(m);
      grad_ += anchor_weight_ * anchor_grad_;
    }
    const float w = static_cast<float>(m) / static_cast<float>(n) * aligner.signature_scale();
    for (Eigen::Index k = 0; k < m; ++k) {
      grad_output.block(first_row, columns_[static_cast<size_t>(k)], d, 1) = w * grad_.col(k);
    }
    return loss;
  }

  // Σ over the one-door columns of −log softmax(logits)_wall, logits in rows [walls, 2 walls).
  double wall_head_loss(nn::MatrixRef grad_output, const nn::ConstMatrixRef& output, const std::vector<int>& wall,
                        int walls, Eigen::Index n) const {
    double loss = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const int y = wall[static_cast<size_t>(i)];
      if (y < 0) continue;
      const Eigen::VectorXf logits = output.col(i).segment(walls, walls);
      const float top = logits.maxCoeff();
      const Eigen::VectorXf e = (logits.array() - top).exp().matrix();
      const float sum = e.sum();
      loss += kWallHeadWeight * (static_cast<double>(std::log(sum)) + top - logits(y));
      Eigen::VectorXf g = e / sum;
      g(y) -= 1.0f;
      grad_output.block(walls, i, walls, 1) = (kWallHeadWeight / static_cast<float>(n)) * g;
    }
    return loss;
  }

  float anchor_weight_;
  std::vector<Eigen::Index> columns_;
  std::vector<int> targets_;
  nn::Matrix mu_, grad_, anchor_grad_;
};

class AlignerTrainer : public models::Trainable {
 public:
  AlignerTrainer(Aligner& aligner, EncodedSet train, EncodedSet validation, const AlignerTrainConfig& config,
                 std::string best_path, nlohmann::json extra)
      : aligner_(aligner),
        train_(std::move(train)),
        validation_(std::move(validation)),
        config_(config),
        best_path_(std::move(best_path)),
        extra_(std::move(extra)),
        adam_(aligner.net().parameters(), nn::AdamConfig{.learning_rate = config.learning_rate}),
        loss_(config.anchor_weight) {
    if (config.batch <= 0) throw Error(fmt::format("--batch must be positive (got {})", config.batch));
    if (train_.features.cols() == 0 || validation_.features.cols() == 0) {
      throw Error("aligner training needs training and validation instructions; check the templates");
    }
    aligner_.net().reserve(config.batch);
    batch_features_.resize(train_.features.rows(), config.batch);
    batch_mu_.resize(aligner.walls(), config.batch);
    grad_.resize(aligner.net().config().output, config.batch);
  }

  double train_epoch(int epoch, const ProgressFn& progress, const CancelToken* cancel) override {
    nn::Mlp& net = aligner_.net();
    net.set_training(true);
    Rng rng = Rng::stream(config_.seed, static_cast<uint64_t>(epoch));
    const int64_t n_train = train_.features.cols();
    order_.resize(static_cast<size_t>(n_train));
    std::iota(order_.begin(), order_.end(), 0);
    for (int64_t i = n_train - 1; i > 0; --i) {
      std::swap(order_[static_cast<size_t>(i)], order_[rng.uniform_int(static_cast<uint64_t>(i + 1))]);
    }
    double loss_sum = 0;
    for (int64_t start = 0; start < n_train; start += config_.batch) {
      if (cancel && cancel->cancelled()) throw Cancelled("training interrupted");
      const int n = static_cast<int>(std::min<int64_t>(config_.batch, n_train - start));
      batch_target_.resize(static_cast<size_t>(n));
      batch_wall_.resize(static_cast<size_t>(n));
      for (int k = 0; k < n; ++k) {
        const int64_t i = order_[static_cast<size_t>(start + k)];
        batch_features_.col(k) = train_.features.col(i);
        batch_target_[static_cast<size_t>(k)] = train_.target[static_cast<size_t>(i)];
        batch_wall_[static_cast<size_t>(k)] = train_.wall[static_cast<size_t>(i)];
      }
      nn::ConstMatrixRef output = net.forward(batch_features_.leftCols(n));
      aligner_.output_to_signature(batch_mu_.leftCols(n), output);
      auto grad = grad_.leftCols(n);
      loss_sum +=
          static_cast<double>(loss_(grad, output, batch_mu_.leftCols(n), batch_target_, batch_wall_, aligner_)) * n;
      net.backward(grad);
      adam_.step();
      adam_.zero_grad();
      if (progress) progress(start + n, n_train);
    }
    return loss_sum / static_cast<double>(n_train);
  }

  double validation_loss() override {
    const Eigen::Index n = validation_.features.cols();
    nn::Matrix output(aligner_.net().config().output, n), mu(aligner_.walls(), n), grad(output.rows(), n);
    aligner_.net().predict(output, validation_.features);
    aligner_.output_to_signature(mu, output);
    return loss_(grad, output, mu, validation_.target, validation_.wall, aligner_);
  }

  int64_t train_samples() const override { return train_.features.cols(); }

  void save_best(const models::TrainingHistory& history) override {
    nlohmann::json extra = extra_;
    extra["training"]["best_epoch"] = history.best_epoch;
    extra["training"]["best_validation_loss"] = history.best_validation_loss;
    aligner_.save_file(best_path_, extra);
  }
  // Training takes seconds; there is no resumable state.
  void save_state(const models::TrainingHistory&) override {}

 private:
  Aligner& aligner_;
  EncodedSet train_, validation_;
  AlignerTrainConfig config_;
  std::string best_path_;
  nlohmann::json extra_;
  nn::Adam adam_;
  MixedLoss loss_;
  std::vector<int64_t> order_;
  std::vector<int> batch_target_;
  std::vector<int> batch_wall_;
  nn::Matrix batch_features_, batch_mu_, grad_;
};

}  // namespace

nlohmann::json to_json(const AlignerConfig& c) {
  return {{"hidden", c.hidden},
          {"hidden_layers", c.hidden_layers},
          {"temperature", c.temperature},
          {"match_radius", c.match_radius},
          {"signature_center", c.signature_center},
          {"signature_scale", c.signature_scale},
          {"min_wall_probability", c.min_wall_probability}};
}

AlignerConfig aligner_config_from_json(const nlohmann::json& json) {
  AlignerConfig c;
  try {
    c.hidden = json_count(json.at("hidden"), "hidden");
    c.hidden_layers = json_count(json.at("hidden_layers"), "hidden_layers");
    c.temperature = json.at("temperature").get<float>();
    c.match_radius = json.at("match_radius").get<float>();
    c.signature_center = json.at("signature_center").get<float>();
    c.signature_scale = json.at("signature_scale").get<float>();
    c.min_wall_probability = json.value("min_wall_probability", 0.0f);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("aligner configuration: {}", e.what()));
  }
  return c;
}

AlignerConfig fit_to_maze(AlignerConfig config, const maze::Maze& maze) {
  double center = 0;
  int doors = 0;
  float spacing = std::numeric_limits<float>::infinity();
  for (const maze::Wall& wall : maze.walls()) {
    for (size_t k = 0; k < wall.doors.size(); ++k) {
      center += wall.doors[k].x_center();
      ++doors;
      if (k > 0) spacing = std::min(spacing, wall.doors[k].x_center() - wall.doors[k - 1].x_center());
    }
  }
  // A maze whose walls have one door each: the distance from the door to the side walls.
  if (!std::isfinite(spacing)) spacing = 0.5f * static_cast<float>(maze.width());
  if (config.signature_center == 0) config.signature_center = static_cast<float>(center / std::max(1, doors));
  if (config.signature_scale == 0) config.signature_scale = spacing;
  if (config.match_radius == 0) {
    config.match_radius = spacing * kMatchRadiusCells / kMatchRadiusSpacing *
                          std::sqrt(static_cast<float>(std::max(1, maze.wall_count())) / 2.0f);
  }
  return config;
}

float prototypical_infonce_loss(nn::MatrixRef grad, const nn::ConstMatrixRef& mu, const nn::ConstMatrixRef& prototypes,
                                const std::vector<int>& target, float temperature) {
  const Eigen::Index d = mu.rows(), n = mu.cols(), r_count = prototypes.cols();
  assert(prototypes.rows() == d && grad.rows() == d && grad.cols() == n);
  assert(static_cast<Eigen::Index>(target.size()) == n);
  double loss = 0;
  std::vector<double> logits(static_cast<size_t>(r_count));
  for (Eigen::Index i = 0; i < n; ++i) {
    double top = -std::numeric_limits<double>::infinity();
    for (Eigen::Index r = 0; r < r_count; ++r) {
      const double dist2 = static_cast<double>((mu.col(i) - prototypes.col(r)).squaredNorm());
      logits[static_cast<size_t>(r)] = -dist2 / temperature;
      top = std::max(top, logits[static_cast<size_t>(r)]);
    }
    double sum = 0;
    for (double l : logits) sum += std::exp(l - top);
    const double log_sum = top + std::log(sum);
    const int y = target[static_cast<size_t>(i)];
    assert(y >= 0 && y < r_count);
    loss += log_sum - logits[static_cast<size_t>(y)];
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(d);
    for (Eigen::Index r = 0; r < r_count; ++r) {
      expected += std::exp(logits[static_cast<size_t>(r)] - log_sum) * prototypes.col(r).cast<double>();
    }
    const Eigen::VectorXd g =
        (2.0 / (temperature * static_cast<double>(n))) * (expected - prototypes.col(y).cast<double>());
    grad.col(i) = g.cast<float>();
  }
  return static_cast<float>(loss / static_cast<double>(n));
}

float prototype_anchor_loss(nn::MatrixRef grad, const nn::ConstMatrixRef& mu, const nn::ConstMatrixRef& prototypes,
                            const std::vector<int>& target) {
  const Eigen::Index n = mu.cols();
  assert(grad.rows() == mu.rows() && grad.cols() == n && static_cast<Eigen::Index>(target.size()) == n);
  double loss = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto difference = mu.col(i) - prototypes.col(target[static_cast<size_t>(i)]);
    loss += static_cast<double>(difference.squaredNorm());
    grad.col(i) = (2.0f / static_cast<float>(n)) * difference;
  }
  return static_cast<float>(loss / static_cast<double>(n));
}

std::vector<RouteScore> Match::nearest(size_t count) const {
  std::vector<RouteScore> sorted = scores;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const RouteScore& a, const RouteScore& b) { return a.distance < b.distance; });
  if (sorted.size() > count) sorted.resize(count);
  return sorted;
}

nlohmann::ordered_json to_json(const Match& m, const maze::Maze& maze) {
  using ordered = nlohmann::ordered_json;
  ordered tokens = ordered::array(), corrections = ordered::array();
  for (const Token& t : m.analysis.tokens) tokens.push_back(t.text);
  for (const auto& [typed, fixed] : m.analysis.corrections) corrections.push_back({{"typed", typed}, {"read_as", fixed}});
  ordered scores = ordered::array();
  for (const RouteScore& s : m.scores) {
    std::vector<std::string> doors;
    for (const int color : maze.route_colors(s.route)) doors.push_back(maze.palette()[static_cast<size_t>(color)]);
    scores.push_back({{"route", s.route}, {"doors", doors}, {"distance", s.distance}, {"probability", s.probability}});
  }
  ordered j = {{"instruction", m.instruction}, {"accepted", m.accepted}, {"rejection", rejection_code(m.rejection)},
               {"reason", m.reason},           {"one_door", m.one_door}, {"tokens", tokens},
               {"corrections", corrections}};
  j["wall"] = m.wall >= 0 ? ordered(maze::Maze::wall_name(m.wall)) : ordered(nullptr);
  j["signature"] = m.has_signature ? ordered(m.signature) : ordered(nullptr);
  if (m.one_door) j["names_wall"] = m.names_wall;
  if (!m.wall_probability.empty()) j["wall_probability"] = m.wall_probability;
  j["scores"] = scores;
  j["routes"] = m.routes;
  // The set of routes with their doors, and what constrained it.
  ordered route_set = ordered::array();
  for (const int r : m.routes) {
    std::vector<std::string> doors;
    for (const int color : maze.route_colors(r)) doors.push_back(maze.palette()[static_cast<size_t>(color)]);
    route_set.push_back({{"route", r}, {"doors", doors}});
  }
  j["route_set"] = route_set;
  j["constrained"] = m.constrained;
  j["constraints"] = m.constraints;
  const int chosen = m.chosen_route >= 0 ? m.chosen_route : (m.routes.size() == 1 ? m.routes.front() : -1);
  j["chosen_route"] = m.accepted && chosen >= 0 ? ordered(chosen) : ordered(nullptr);
  if (m.lateral_targets) {
    ordered targets = ordered::array();
    for (const float t : *m.lateral_targets) targets.push_back(std::isnan(t) ? ordered(nullptr) : ordered(t));
    j["lateral_targets"] = targets;
  } else {
    j["lateral_targets"] = nullptr;
  }
  if (!m.accepted && m.has_signature) {
    ordered nearest = ordered::array();
    for (const RouteScore& s : m.nearest(3)) nearest.push_back({{"route", s.route}, {"distance", s.distance}});
    j["nearest"] = nearest;
  }
  return j;
}

Aligner::Aligner(const EncoderConfig& encoder, Lexicon lexicon, const AlignerConfig& config, nn::Matrix centroids,
                 const maze::Maze& maze, bool wall_head)
    : encoder_(encoder, std::move(lexicon)),
      config_(fit_to_maze(config, maze)),
      maze_(maze),
      centroids_(std::move(centroids)),
      wall_head_(wall_head && maze.wall_count() > 1),
      constraint_lexicon_(constraint_lexicon(encoder_.lexicon())) {
  if (centroids_.rows() != maze.wall_count() || centroids_.cols() != maze.route_count()) {
    throw Error(fmt::format("aligner centroids must be ({}, {}) for the map '{}', got ({}, {})", maze.wall_count(),
                            maze.route_count(), maze.name(), centroids_.rows(), centroids_.cols()));
  }
  if (encoder_.lexicon().colors() != maze.palette() || encoder_.lexicon().walls() != maze.wall_count()) {
    throw Error(fmt::format("the aligner's lexicon (colours {}, {} walls) is not the map '{}''s ({}, {} walls)",
                            encoder_.lexicon().colors_text(), encoder_.lexicon().walls(), maze.name(),
                            encoder_.lexicon().for_maze(maze).colors_text(), maze.wall_count()));
  }
  if (!(config_.temperature > 0) || !(config_.match_radius > 0) || !(config_.signature_scale > 0)) {
    throw Error("aligner temperature, match radius and signature scale must be positive");
  }
  for (int w = 0; w < maze.wall_count(); ++w) {
    const auto doors = static_cast<Eigen::Index>(maze.walls()[static_cast<size_t>(w)].doors.size());
    nn::Matrix p = nn::Matrix::Zero(1, doors);
    nn::Matrix count = nn::Matrix::Zero(1, doors);
    for (int r = 0; r < maze.route_count(); ++r) {
      const int slot = maze.route_slots(r)[static_cast<size_t>(w)];
      p(0, slot) += centroids_(w, r);
      count(0, slot) += 1.0f;
    }
    wall_prototypes_.push_back(p.cwiseQuotient(count));
  }
  const int outputs = maze.wall_count() * (wall_head_ ? 2 : 1);
  net_ = nn::Mlp({.input = encoder_.dimension(),
                  .hidden = config_.hidden,
                  .output = outputs,
                  .hidden_layers = config_.hidden_layers,
                  .layer_norm = true});
  net_.set_sparse_input(true);  // hashed bag-of-words features: a few dozen of `dimension` are non-zero
  net_.reserve(kPredictBatch);
  features_.resize(encoder_.dimension(), 1);
  output_.resize(outputs, 1);
}

void Aligner::init(Rng& rng) { net_.init(rng); }

void Aligner::output_to_signature(nn::MatrixRef mu, const nn::ConstMatrixRef& output) const {
  mu = (config_.signature_scale * output.topRows(walls()).array() + config_.signature_center).matrix();
}

void Aligner::project(nn::MatrixRef mu, const nn::ConstMatrixRef& features) {
  nn::Matrix output(net_.config().output, features.cols());
  net_.predict(output, features);
  output_to_signature(mu, output);
}

Match Aligner::match(std::string_view instruction, const ReadingContext& context) {
  Analysis analysis = analyze_instruction(instruction, constraint_lexicon_);
  switch (analysis.rejection) {  // bytes and length: the plain path refuses them the same way
    case Rejection::kEmpty:
    case Rejection::kTooLong:
    case Rejection::kInvalidUtf8:
    case Rejection::kControlCharacter:
      return match_words(instruction);
    default:
      break;
  }
  const ConstraintReading reading = read_constraints(analysis, constraint_lexicon_, maze_);
  if (!reading.constrained) return match_words(instruction);
  return match_constrained(instruction, std::move(analysis), reading, context);
}

Match Aligner::match_constrained(std::string_view instruction, Analysis analysis, const ConstraintReading& reading,
                                 const ReadingContext& context) {
  Match m;
  m.instruction = printable_text(instruction);
  m.analysis = std::move(analysis);
  m.constrained = true;
  const auto refuse = [&](Rejection rejection, std::string reason) {
    m.rejection = rejection;
    m.reason = std::move(reason);
    return m;
  };
  if (m.analysis.rejection == Rejection::kGibberish || m.analysis.rejection == Rejection::kUnknownColor) {
    return refuse(m.analysis.rejection, m.analysis.reason);
  }
  if (reading.rejection != Rejection::kNone) return refuse(reading.rejection, reading.reason);
  std::optional<std::vector<int>> aligner_routes;
  if (!reading.aligner_text.empty()) {
    const Match doors = match_words(reading.aligner_text);
    m.has_signature = doors.has_signature;
    m.signature = doors.signature;
    m.scores = doors.scores;
    m.wall_probability = doors.wall_probability;
    if (!doors.accepted) {
      return refuse(doors.rejection, fmt::format("the doors to take (\"{}\"): {}", reading.aligner_text, doors.reason));
    }
    aligner_routes = doors.routes;
  }
  RouteSetResult set = allowed_routes(reading, maze_, aligner_routes, context);
  m.constraints = std::move(set.constraints);
  if (set.rejection != Rejection::kNone) return refuse(set.rejection, std::move(set.reason));
  m.routes = std::move(set.routes);
  m.accepted = true;
  // The route followed: the shortest to the goal through its doors, by the
  // planner's route field (planner/route_field.h) from where the agent is, on
  // a grid of whole cells (16 times fewer nodes than the planner's; the choice
  // needs only which route is shortest, and a match stays within milliseconds).
  planner::FieldParams coarse;
  coarse.resolution = 1;
  const float x = context.x.value_or(maze_.start().x_center()), y = context.y.value_or(maze_.start().y_center());
  const float goal_x = context.goal_x.value_or(maze_.goal().x_center());
  const float goal_y = context.goal_y.value_or(maze_.goal().y_center());
  float best = std::numeric_limits<float>::infinity();
  for (const int r : m.routes) {
    const planner::RouteField field(maze_, goal_x, goal_y, maze_.route_slots(r), coarse);
    if (const float cost = field(x, y); cost < best) best = cost, m.chosen_route = r;
  }
  // Lateral targets: a wall whose doors the set fixes gets that door, a wall
  // it leaves entirely free (every door with every choice of the others) NaN;
  // when the set is not such a product, the chosen route's doors.
  std::vector<float> targets(static_cast<size_t>(walls()), kNaN);
  size_t product = 1;
  for (int w = 0; w < walls(); ++w) {
    std::vector<int> slots;
    for (const int r : m.routes) slots.push_back(maze_.route_slots(r)[static_cast<size_t>(w)]);
    std::sort(slots.begin(), slots.end());
    slots.erase(std::unique(slots.begin(), slots.end()), slots.end());
    const auto doors = maze_.walls()[static_cast<size_t>(w)].doors.size();
    if (slots.size() == 1) {
      targets[static_cast<size_t>(w)] = wall_prototypes(w)(0, slots.front());
    } else if (slots.size() == doors) {
      product *= doors;
    } else {
      product = 0;
    }
  }
  if (m.routes.size() == 1) {
    const auto column = centroids_.col(m.routes.front());
    targets.assign(column.data(), column.data() + column.size());
  } else if (product != m.routes.size()) {
    const auto column = centroids_.col(m.chosen_route);
    targets.assign(column.data(), column.data() + column.size());
  }
  m.lateral_targets = std::move(targets);
  return m;
}

Match Aligner::match_words(std::string_view instruction) {
  Match m;
  m.instruction = printable_text(instruction);
  m.analysis = encoder_.analyze(instruction);
  const Analysis& a = m.analysis;
  const int walls = this->walls();
  m.one_door = walls > 1 && a.colors.size() == 1;
  if (!a.tokens.empty()) {
    encoder_.encode(features_.col(0), a);
    net_.predict(output_, features_);
    m.has_signature = true;
    m.signature.resize(static_cast<size_t>(walls));
    for (int w = 0; w < walls; ++w) {
      m.signature[static_cast<size_t>(w)] = config_.signature_scale * output_(w, 0) + config_.signature_center;
    }
    if (m.one_door) {
      // One door names wall A for aligners without a wall head, and for any
      // aligner when no word names a wall ("take the red door", "at first
      // cross the red gap"): the head decides only which wall a marker names.
      m.wall = 0;
      const Lexicon& lexicon = encoder_.lexicon();
      m.names_wall = !lexicon.has_wall_markers() ||
                     std::any_of(a.tokens.begin(), a.tokens.end(),
                                 [&](const Token& t) { return lexicon.is_wall_marker(t.text); });
      if (wall_head_) {
        const Eigen::VectorXf logits = output_.col(0).segment(walls, walls);
        const Eigen::VectorXf e = (logits.array() - logits.maxCoeff()).exp().matrix();
        m.wall_probability.assign(e.data(), e.data() + e.size());
        for (float& p : m.wall_probability) p /= e.sum();
        Eigen::Index wall = 0;
        logits.maxCoeff(&wall);
        if (m.names_wall) m.wall = static_cast<int>(wall);
      }
    }
    std::vector<double> logits;
    for (int r = 0; r < maze_.route_count(); ++r) {
      double distance2 = 0;
      for (int w = 0; w < walls; ++w) {
        if (m.one_door && w != m.wall) continue;
        const double d = m.signature[static_cast<size_t>(w)] - centroids_(w, r);
        distance2 += d * d;
      }
      m.scores.push_back({r, static_cast<float>(std::sqrt(distance2)), 0.0f});
      logits.push_back(-distance2 / config_.temperature);
    }
    const double top = *std::max_element(logits.begin(), logits.end());
    double sum = 0;
    for (double l : logits) sum += std::exp(l - top);
    for (size_t r = 0; r < logits.size(); ++r) m.scores[r].probability = static_cast<float>(std::exp(logits[r] - top) / sum);
  }
  if (a.rejection != Rejection::kNone) {
    m.rejection = a.rejection;
    m.reason = a.reason;
    return m;
  }
  const RouteScore best = m.nearest(1).front();
  if (best.distance > config_.match_radius) {
    m.rejection = Rejection::kNoMatch;
    m.reason = fmt::format(
        "the instruction's signature {} is {:.2f} cells from the nearest route prototype (route {}: {}); at most "
        "{:.2f} is accepted",
        signature_text(m.signature), best.distance, best.route, maze_.route_colors_text(best.route),
        config_.match_radius);
    return m;
  }
  if (m.one_door && m.names_wall && !m.wall_probability.empty()) {
    const float p = m.wall_probability[static_cast<size_t>(m.wall)];
    if (p < config_.min_wall_probability) {
      std::string shares;
      for (size_t w = 0; w < m.wall_probability.size(); ++w) {
        shares += fmt::format("{}{} {:.0f}%", w ? ", " : "", maze::Maze::wall_name(static_cast<int>(w)),
                              100 * m.wall_probability[w]);
      }
      m.rejection = Rejection::kAmbiguousWall;
      m.reason = fmt::format(
          "the instruction names one door but not clearly at which wall (the aligner's shares: {}; one "
          "needs at least {:.0f}%); "
          "name the wall, e.g. \"the {} door at the first wall\"",
          shares, 100 * config_.min_wall_probability, maze_.palette()[static_cast<size_t>(m.analysis.colors[0])]);
      return m;
    }
  }
  if (m.one_door)
    match_one_door(m, best);
  else
    match_route(m, best);
  m.accepted = m.rejection == Rejection::kNone;
  return m;
}

void Aligner::match_one_door(Match& m, const RouteScore& best) const {
  const int wall = m.wall;
  const int slot = maze_.route_slots(best.route)[static_cast<size_t>(wall)];
  const int door = maze_.door(wall, slot).color, named = m.analysis.colors[0];
  if (door != named) {
    m.rejection = Rejection::kInconsistent;
    m.reason = fmt::format("the nearest wall-{} door is {} but the instruction names {}{}", maze::Maze::wall_name(wall),
                           maze_.palette()[static_cast<size_t>(door)], maze_.palette()[static_cast<size_t>(named)],
                           maze_.slot_with_color(wall, named) < 0 ? fmt::format(" (wall {} has no {} door)",
                                                                                maze::Maze::wall_name(wall),
                                                                                maze_.palette()[static_cast<size_t>(named)])
                                                                  : std::string());
    return;
  }
  for (int r = 0; r < maze_.route_count(); ++r) {
    if (maze_.route_slots(r)[static_cast<size_t>(wall)] == slot) m.routes.push_back(r);
  }
  std::vector<float> targets(static_cast<size_t>(walls()), kNaN);
  targets[static_cast<size_t>(wall)] = wall_prototypes(wall)(0, slot);
  m.lateral_targets = std::move(targets);
}

void Aligner::match_route(Match& m, const RouteScore& best) const {
  if (!same_colors(maze_, best.route, m.analysis.colors)) {
    m.rejection = Rejection::kInconsistent;
    m.reason = fmt::format("the nearest route prototype is route {} ({}) but the instruction names {}", best.route,
                           maze_.route_colors_text(best.route), colors_text(maze_, m.analysis.colors));
    return;
  }
  m.routes = {best.route};
  const auto column = centroids_.col(best.route);
  m.lateral_targets = std::vector<float>(column.data(), column.data() + column.size());
}

void Aligner::save_file(const std::string& path, const nlohmann::json& extra) const {
  nn::Checkpoint checkpoint;
  checkpoint.kind = kAlignerKind;
  checkpoint.metadata = extra.is_object() ? extra : nlohmann::json::object();
  checkpoint.metadata["encoder"] = to_json(encoder_.config());
  checkpoint.metadata["lexicon"] = encoder_.lexicon().to_json();
  checkpoint.metadata["aligner"] = to_json(config_);
  checkpoint.metadata["wall_head"] = wall_head_;
  checkpoint.metadata["data"]["map"] = models::map_entry(maze_);
  checkpoint.add("centroids", centroids_);
  net_.save(checkpoint, "aligner");
  nn::save_checkpoint(path, checkpoint);
}

Aligner Aligner::load_file(const std::string& path, const maze::Maze& maze) {
  const nn::Checkpoint checkpoint = nn::load_checkpoint(path, kAlignerKind, "slgp train-lang");
  if (const auto problem = models::model_map_problem(checkpoint, path, maze)) {
    throw Error(*problem + "; pass --map with the aligner's map, or train one for this map with `slgp train-lang --map`");
  }
  try {
    const nlohmann::json& meta = checkpoint.metadata;
    if (!meta.contains("encoder") || !meta.contains("lexicon") || !meta.contains("aligner")) {
      checkpoint.fail("the encoder, lexicon or aligner configuration is missing; " + checkpoint.retrain_hint());
    }
    // Aligners from before maps: ColorDoor's, without a wall head.
    const bool wall_head = meta.contains("wall_head") && meta.at("wall_head").get<bool>();
    Aligner aligner(encoder_config_from_json(meta.at("encoder")), Lexicon::from_json(meta.at("lexicon")),
                    aligner_config_from_json(meta.at("aligner")),
                    checkpoint.get("centroids", maze.wall_count(), maze.route_count()), maze, wall_head);
    aligner.net_.load(checkpoint, "aligner");
    aligner.metadata_ = meta;
    return aligner;
  } catch (const nlohmann::json::exception& e) {
    checkpoint.fail(fmt::format("{}; {}", e.what(), checkpoint.retrain_hint()));
  } catch (const Error& e) {
    if (std::string(e.what()).starts_with("checkpoint file")) throw;
    checkpoint.fail(fmt::format("{}; {}", e.what(), checkpoint.retrain_hint()));
  }
}

std::optional<Corpus> corpus_of(const Aligner& aligner) {
  const nlohmann::json& meta = aligner.metadata();
  if (!meta.contains("corpus")) return std::nullopt;
  try {
    return parse_corpus(meta.at("corpus").at("templates").get<std::string>(), meta.at("corpus").at("vocabulary"));
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("the aligner's corpus metadata is damaged ({}); retrain it with `slgp train-lang`",
                            e.what()));
  }
}

nlohmann::json to_json(const AlignerTrainConfig& c) {
  return {{"epochs", c.epochs},
          {"patience", c.patience},
          {"batch", c.batch},
          {"learning_rate", c.learning_rate},
          {"anchor_weight", c.anchor_weight},
          {"seed", c.seed},
          {"train_draws", c.train_draws},
          {"validation_draws", c.validation_draws},
          {"heldout_draws", c.heldout_draws},
          {"typo_probability", c.typo_probability},
          {"negatives_per_kind", c.negatives_per_kind},
          {"demonstrations", to_json(c.demonstrations)}};
}

nlohmann::ordered_json to_json(const MatchMetrics& m) {
  nlohmann::ordered_json failures = nlohmann::ordered_json::array();
  for (const auto& [text, what] : m.failures) failures.push_back({{"instruction", text}, {"result", what}});
  nlohmann::ordered_json templates = nlohmann::ordered_json::array();
  for (const auto& [id, counts] : m.by_template) {
    templates.push_back({{"template", id}, {"instructions", counts.first}, {"correct", counts.second}});
  }
  return {{"set", m.name},
          {"instructions", m.instructions},
          {"correct", m.correct},
          {"wrong", m.wrong},
          {"rejected", m.rejected},
          {"accuracy", m.accuracy},
          {"mean_distance", m.mean_distance},
          {"max_distance", m.max_distance},
          {"rejections", m.rejections},
          {"failures", failures},
          {"templates", templates}};
}

MatchMetrics evaluate_matches(Aligner& aligner, const std::vector<Instruction>& instructions, const std::string& name) {
  MatchMetrics metrics;
  metrics.name = name;
  const maze::Maze& maze = aligner.maze();
  double distance_sum = 0;
  for (const Instruction& in : instructions) {
    const Match m = aligner.match(in.text);
    ++metrics.instructions;
    ++metrics.by_template[in.template_id].first;
    std::string what;
    if (!m.accepted) {
      ++metrics.rejected;
      ++metrics.rejections[std::string(rejection_code(m.rejection))];
      what = fmt::format("rejected ({}): {}", rejection_code(m.rejection), m.reason);
    } else {
      float distance = 0;
      bool correct = false;
      if (in.one_door) {
        const int slot = maze.slot_with_color(in.wall, in.colors[static_cast<size_t>(in.wall)]);
        correct = m.one_door && m.wall == in.wall &&
                  maze.route_slots(m.routes.front())[static_cast<size_t>(in.wall)] == slot;
        distance = std::abs(m.signature[static_cast<size_t>(in.wall)] - aligner.wall_prototypes(in.wall)(0, slot));
      } else {
        correct = !m.one_door && m.routes.front() == in.route;
        const Eigen::Map<const Eigen::VectorXf> mu(m.signature.data(), static_cast<Eigen::Index>(m.signature.size()));
        distance = (mu - aligner.centroids().col(in.route)).norm();
      }
      distance_sum += distance;
      metrics.max_distance = std::max(metrics.max_distance, static_cast<double>(distance));
      metrics.by_template[in.template_id].second += correct;
      if (correct) {
        ++metrics.correct;
      } else {
        ++metrics.wrong;
        what = fmt::format("matched {}, expected {}", describe_matched_routes(m, maze),
                           in.one_door ? fmt::format("the {} door at wall {}",
                                                     maze.palette()[static_cast<size_t>(in.colors[static_cast<size_t>(in.wall)])],
                                                     maze::Maze::wall_name(in.wall))
                                       : fmt::format("route {} ({})", in.route, maze.route_colors_text(in.route)));
      }
    }
    if (!what.empty() && metrics.failures.size() < kFailuresKept) metrics.failures.emplace_back(in.text, what);
  }
  const int accepted = metrics.correct + metrics.wrong;
  if (accepted > 0) metrics.mean_distance = distance_sum / accepted;
  if (metrics.instructions > 0) metrics.accuracy = static_cast<double>(metrics.correct) / metrics.instructions;
  return metrics;
}

MatchMetrics evaluate_rejections(Aligner& aligner, const std::vector<NegativeInstruction>& negatives) {
  MatchMetrics metrics;
  metrics.name = "negatives";
  for (const NegativeInstruction& n : negatives) {
    const Match m = aligner.match(n.text);
    ++metrics.instructions;
    std::string what;
    if (m.accepted) {
      ++metrics.wrong;
      what = fmt::format("accepted as route {}; expected rejection '{}'", m.routes.front(), rejection_code(n.expected));
    } else {
      ++metrics.rejected;
      ++metrics.rejections[std::string(rejection_code(m.rejection))];
      if (m.rejection == n.expected)
        ++metrics.correct;
      else
        what = fmt::format("rejected as '{}', expected '{}'", rejection_code(m.rejection), rejection_code(n.expected));
    }
    if (!what.empty() && metrics.failures.size() < kFailuresKept) {
      metrics.failures.emplace_back(m.instruction, what);
    }
  }
  if (metrics.instructions > 0) metrics.accuracy = static_cast<double>(metrics.correct) / metrics.instructions;
  return metrics;
}

AlignerTrainingResult train_aligner(const Corpus& corpus, const Lexicon& base_lexicon, const EncoderConfig& encoder,
                                    const AlignerConfig& config, const AlignerTrainConfig& train,
                                    const std::string& best_path, const nlohmann::json& provenance,
                                    const models::EpochFn& on_epoch, const CancelToken* cancel,
                                    const maze::Maze& maze) {
  AlignerTrainingResult result;
  const Lexicon lexicon = base_lexicon.for_maze(maze);
  const std::vector<Demonstration> demos = make_demonstrations(train.demonstrations, train.seed ^ kDemoSalt, maze);
  result.prototypes = route_prototypes(demos, maze);
  Aligner aligner(encoder, lexicon, config, result.prototypes.centroids, maze);
  result.config = aligner.config();
  Rng init_rng = Rng::stream(train.seed, kInitSalt);
  aligner.init(init_rng);

  const NoiseConfig noise{.typo_probability = train.typo_probability};
  const NoiseConfig typos{.typo_probability = 1.0};
  // Instructions are drawn per template and route: past kReferenceRoutes routes the
  // draws a pair shrink, so a map of many routes (192 on four walls of 4, 4, 4, 3
  // doors) trains on about as many instructions as four-doors (16 routes) and
  // every route is still drawn from every template at least once.
  // One-door templates are few and their doors fewer than routes: a door gets
  // kOneDoorDrawFactor times the draws, unshrunk, so the wall head sees every
  // filler of a slot ("at first", "firstly", ...) with every door (a head that
  // saw "firstly" twice read "firstly get through the green opening" at wall D).
  constexpr int kReferenceRoutes = 16;
  const int routes = std::max(maze.route_count(), kReferenceRoutes);
  auto draw = [&](Split split, int draws, const NoiseConfig& n, uint64_t salt, int one_door_factor) {
    const int scaled = std::max(1, static_cast<int>(std::lround(static_cast<double>(draws) * kReferenceRoutes / routes)));
    return generate_instructions(corpus, split, scaled, n, lexicon, train.seed ^ salt, maze, draws * one_door_factor);
  };
  const auto train_set = draw(Split::kTrain, train.train_draws, noise, kTrainDrawSalt, kOneDoorDrawFactor);
  const auto validation_set = draw(Split::kTrain, train.validation_draws, noise, kValidationDrawSalt, kOneDoorDrawFactor);
  const auto heldout_set = draw(Split::kHeldOut, train.heldout_draws, noise, kHeldOutDrawSalt, 1);
  const auto heldout_typo_set = draw(Split::kHeldOut, train.heldout_draws, typos, kTypoDrawSalt, 1);
  if (heldout_set.empty()) {
    throw Error(fmt::format("the corpus has no held-out template for the map '{}' ({} walls): add templates naming "
                            "{{A}} to {{{}}}",
                            maze.name(), maze.wall_count(), maze::Maze::wall_name(maze.wall_count() - 1)));
  }
  EncodedSet train_encoded = encode_set(aligner.encoder(), train_set, maze);
  EncodedSet validation_encoded = encode_set(aligner.encoder(), validation_set, maze);
  result.train_instructions = static_cast<int>(train_encoded.target.size());
  result.validation_instructions = static_cast<int>(validation_encoded.target.size());
  if (train_encoded.skipped + validation_encoded.skipped > 0) {
    throw Error(
        fmt::format("{} generated training instructions fail the lexical checks; the templates or the "
                    "vocabulary use words the lexicon does not know",
                    train_encoded.skipped + validation_encoded.skipped));
  }

  nlohmann::json extra = provenance.is_object() ? provenance : nlohmann::json::object();
  extra["corpus"] = {{"templates", corpus.templates_text}, {"vocabulary", corpus.vocabulary_json}};
  extra["training"] = to_json(train);
  extra["training"]["train_instructions"] = result.train_instructions;
  extra["training"]["validation_instructions"] = result.validation_instructions;
  extra["prototypes"] = to_json(result.prototypes, maze);
  AlignerTrainer trainer(aligner, std::move(train_encoded), std::move(validation_encoded), train, best_path, extra);
  result.history =
      models::run_training(trainer, {}, {.max_epochs = train.epochs, .patience = train.patience}, on_epoch, {}, cancel);
  if (result.history.interrupted || result.history.best_epoch == 0) return result;

  Aligner best = Aligner::load_file(best_path, maze);
  result.metrics.push_back(evaluate_matches(best, train_set, "train"));
  result.metrics.push_back(evaluate_matches(best, validation_set, "validation"));
  result.metrics.push_back(evaluate_matches(best, heldout_set, "heldout"));
  result.metrics.push_back(evaluate_matches(best, heldout_typo_set, "heldout_typos"));
  result.metrics.push_back(evaluate_rejections(
      best, negative_instructions(corpus, lexicon, train.negatives_per_kind, train.seed ^ kNegativeSalt, maze)));
  result.constraints =
      evaluate_constraints(best, constraint_instructions(maze, train.heldout_draws, train.seed ^ kConstraintSalt));
  return result;
}

std::string describe_matched_routes(const Match& m, const maze::Maze& maze) {
  if (m.routes.empty()) return "";
  if (m.constrained && m.routes.size() > 1) {
    std::string listed, constraints;
    for (const int r : m.routes) listed += fmt::format("{}{}", listed.empty() ? "" : ", ", maze.route_short_label(r));
    for (const std::string& c : m.constraints) constraints += (constraints.empty() ? "" : "; ") + c;
    const int chosen = m.chosen_route >= 0 ? m.chosen_route : m.routes.front();
    return fmt::format("{} routes ({}): {}; following route {} ({})", m.routes.size(), constraints, listed, chosen,
                       maze.route_colors_text(chosen, " then "));
  }
  const int route = m.routes.front();
  const std::vector<int> slots = maze.route_slots(route);
  auto door_text = [&](int w) {
    const maze::Door& door = maze.door(w, slots[static_cast<size_t>(w)]);
    return fmt::format("the {} door at wall {} (x {:.1f})", maze.palette()[static_cast<size_t>(door.color)],
                       maze::Maze::wall_name(w), door.x_center());
  };
  if (m.one_door) {
    std::string routes, others;
    for (const int r : m.routes) routes += (routes.empty() ? "" : ", ") + std::to_string(r);
    if (m.routes.size() > 4) routes = fmt::format("{} routes", m.routes.size());
    else routes = "routes " + routes;
    for (int w = 0; w < maze.wall_count(); ++w) {
      if (w != m.wall) others += (others.empty() ? "" : " and ") + maze::Maze::wall_name(w);
    }
    return fmt::format("{}: {}, any door at wall{} {}", routes, door_text(m.wall), maze.wall_count() > 2 ? "s" : "",
                       others);
  }
  std::string text = fmt::format("route {}: ", route);
  for (int w = 0; w < maze.wall_count(); ++w) text += (w == 0 ? "" : ", then ") + door_text(w);
  return text;
}

}  // namespace slgp::language
