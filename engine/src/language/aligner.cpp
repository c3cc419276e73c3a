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

namespace slgp::language {
namespace {

namespace cd = colordoor;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr size_t kFailuresKept = 20;
constexpr int kPredictBatch = 256;  // columns per Mlp::predict chunk

// Seeds of the separate random streams of one training run.
constexpr uint64_t kTrainDrawSalt = 0x7261696E, kValidationDrawSalt = 0x76616C69, kHeldOutDrawSalt = 0x68656C64,
                   kTypoDrawSalt = 0x7479706F, kNegativeSalt = 0x6E656761, kDemoSalt = 0x64656D6F,
                   kInitSalt = 0x696E6974;

bool same_colors(int route, const std::vector<int>& colors) {
  std::array<int, 2> named = {colors[0], colors[1]};
  std::array<int, 2> doors = {static_cast<int>(cd::route_color_a(route)), static_cast<int>(cd::route_color_b(route))};
  std::sort(named.begin(), named.end());
  std::sort(doors.begin(), doors.end());
  return named == doors;
}

std::string route_doors(int route) { return cd::route_colors_text(route); }

// Features and targets of a set of instructions, for training.
struct EncodedSet {
  nn::Matrix features;      // (dimension, n)
  std::vector<int> target;  // route (two-door) or wall-A colour (one-door)
  std::vector<uint8_t> one_door;
  int skipped = 0;  // instructions the lexical checks rejected (a corpus problem)
};

EncodedSet encode_set(const HashedEncoder& encoder, const std::vector<Instruction>& instructions) {
  EncodedSet set;
  std::vector<Analysis> analyses;
  for (const Instruction& in : instructions) {
    Analysis a = encoder.analyze(in.text);
    if (a.rejection != Rejection::kNone) {
      ++set.skipped;
      continue;
    }
    set.target.push_back(in.one_door ? in.color_a : in.route);
    set.one_door.push_back(in.one_door);
    analyses.push_back(std::move(a));
  }
  set.features.resize(encoder.dimension(), static_cast<Eigen::Index>(analyses.size()));
  for (size_t i = 0; i < analyses.size(); ++i)
    encoder.encode(set.features.col(static_cast<Eigen::Index>(i)), analyses[i]);
  return set;
}

// The mixed two-door / one-door loss of a batch: two-door columns use both
// coordinates and the 9 route centroids, one-door columns the wall-A
// coordinate and the 3 wall-A prototypes. Writes grad (2, n) w.r.t. the
// network output (not μ) and returns the mean loss.
class MixedLoss {
 public:
  explicit MixedLoss(float anchor_weight) : anchor_weight_(anchor_weight) {}

  float operator()(nn::MatrixRef grad_output, const nn::ConstMatrixRef& mu, const std::vector<int>& target,
                   const std::vector<uint8_t>& one_door, const Aligner& aligner) {
    const Eigen::Index n = mu.cols();
    two_.clear();
    one_.clear();
    for (Eigen::Index i = 0; i < n; ++i) (one_door[static_cast<size_t>(i)] ? one_ : two_).push_back(i);
    grad_output.setZero();
    double loss = 0;
    const float scale = aligner.signature_scale();
    if (!two_.empty()) {
      const auto m = static_cast<Eigen::Index>(two_.size());
      mu2_.resize(2, m);
      grad2_.resize(2, m);
      t2_.resize(two_.size());
      for (Eigen::Index k = 0; k < m; ++k) {
        mu2_.col(k) = mu.col(two_[static_cast<size_t>(k)]);
        t2_[static_cast<size_t>(k)] = target[static_cast<size_t>(two_[static_cast<size_t>(k)])];
      }
      loss += prototypical_infonce_loss(grad2_, mu2_, aligner.centroids(), t2_, aligner.config().temperature) *
              static_cast<double>(m);
      if (anchor_weight_ > 0) {
        anchor_grad_.resize(2, m);
        loss += anchor_weight_ * prototype_anchor_loss(anchor_grad_, mu2_, aligner.centroids(), t2_) *
                static_cast<double>(m);
        grad2_ += anchor_weight_ * anchor_grad_;
      }
      const float w = static_cast<float>(m) / static_cast<float>(n) * scale;
      for (Eigen::Index k = 0; k < m; ++k) grad_output.col(two_[static_cast<size_t>(k)]) = w * grad2_.col(k);
    }
    if (!one_.empty()) {
      const auto m = static_cast<Eigen::Index>(one_.size());
      mu1_.resize(1, m);
      grad1_.resize(1, m);
      t1_.resize(one_.size());
      for (Eigen::Index k = 0; k < m; ++k) {
        mu1_(0, k) = mu(0, one_[static_cast<size_t>(k)]);
        t1_[static_cast<size_t>(k)] = target[static_cast<size_t>(one_[static_cast<size_t>(k)])];
      }
      const nn::Matrix wall_a = aligner.wall_a_prototypes();
      loss +=
          prototypical_infonce_loss(grad1_, mu1_, wall_a, t1_, aligner.config().temperature) * static_cast<double>(m);
      if (anchor_weight_ > 0) {
        anchor_grad_.resize(1, m);
        loss += anchor_weight_ * prototype_anchor_loss(anchor_grad_, mu1_, wall_a, t1_) * static_cast<double>(m);
        grad1_ += anchor_weight_ * anchor_grad_;
      }
      const float w = static_cast<float>(m) / static_cast<float>(n) * scale;
      for (Eigen::Index k = 0; k < m; ++k) grad_output(0, one_[static_cast<size_t>(k)]) = w * grad1_(0, k);
    }
    return static_cast<float>(loss / static_cast<double>(n));
  }

 private:
  float anchor_weight_;
  std::vector<Eigen::Index> two_, one_;
  std::vector<int> t2_, t1_;
  nn::Matrix mu2_, grad2_, mu1_, grad1_, anchor_grad_;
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
    batch_mu_.resize(2, config.batch);
    grad_.resize(2, config.batch);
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
      batch_one_door_.resize(static_cast<size_t>(n));
      for (int k = 0; k < n; ++k) {
        const int64_t i = order_[static_cast<size_t>(start + k)];
        batch_features_.col(k) = train_.features.col(i);
        batch_target_[static_cast<size_t>(k)] = train_.target[static_cast<size_t>(i)];
        batch_one_door_[static_cast<size_t>(k)] = train_.one_door[static_cast<size_t>(i)];
      }
      nn::ConstMatrixRef output = net.forward(batch_features_.leftCols(n));
      aligner_.output_to_signature(batch_mu_.leftCols(n), output);
      auto grad = grad_.leftCols(n);
      loss_sum += static_cast<double>(loss_(grad, batch_mu_.leftCols(n), batch_target_, batch_one_door_, aligner_)) * n;
      net.backward(grad);
      adam_.step();
      adam_.zero_grad();
      if (progress) progress(start + n, n_train);
    }
    return loss_sum / static_cast<double>(n_train);
  }

  double validation_loss() override {
    nn::Matrix mu(2, validation_.features.cols()), grad(2, validation_.features.cols());
    aligner_.project(mu, validation_.features);
    return loss_(grad, mu, validation_.target, validation_.one_door, aligner_);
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
  std::vector<uint8_t> batch_one_door_;
  nn::Matrix batch_features_, batch_mu_, grad_;
};

}  // namespace

nlohmann::json to_json(const AlignerConfig& c) {
  return {{"hidden", c.hidden},
          {"hidden_layers", c.hidden_layers},
          {"temperature", c.temperature},
          {"match_radius", c.match_radius},
          {"signature_center", c.signature_center},
          {"signature_scale", c.signature_scale}};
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
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("aligner configuration: {}", e.what()));
  }
  return c;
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

nlohmann::ordered_json to_json(const Match& m) {
  nlohmann::ordered_json tokens = nlohmann::ordered_json::array(), corrections = nlohmann::ordered_json::array();
  for (const Token& t : m.analysis.tokens) tokens.push_back(t.text);
  for (const auto& [typed, fixed] : m.analysis.corrections)
    corrections.push_back({{"typed", typed}, {"read_as", fixed}});
  nlohmann::ordered_json scores = nlohmann::ordered_json::array();
  for (const RouteScore& s : m.scores) {
    scores.push_back(
        {{"route", s.route},
         {"doors", {cd::color_name(cd::route_color_a(s.route)), cd::color_name(cd::route_color_b(s.route))}},
         {"distance", s.distance},
         {"probability", s.probability}});
  }
  nlohmann::ordered_json j = {
      {"instruction", m.instruction}, {"accepted", m.accepted}, {"rejection", rejection_code(m.rejection)},
      {"reason", m.reason},           {"one_door", m.one_door}, {"tokens", tokens},
      {"corrections", corrections}};
  using ordered = nlohmann::ordered_json;
  j["signature"] = m.has_signature ? ordered{m.signature[0], m.signature[1]} : ordered(nullptr);
  j["scores"] = scores;
  j["routes"] = m.routes;
  if (m.lateral_targets) {
    const auto& t = *m.lateral_targets;
    j["lateral_targets"] = {t[0], std::isnan(t[1]) ? ordered(nullptr) : ordered(t[1])};
  } else {
    j["lateral_targets"] = nullptr;
  }
  if (!m.accepted && m.has_signature) {
    nlohmann::ordered_json nearest = nlohmann::ordered_json::array();
    for (const RouteScore& s : m.nearest(3)) nearest.push_back({{"route", s.route}, {"distance", s.distance}});
    j["nearest"] = nearest;
  }
  return j;
}

Aligner::Aligner(const EncoderConfig& encoder, Lexicon lexicon, const AlignerConfig& config, nn::Matrix centroids)
    : encoder_(encoder, std::move(lexicon)), config_(config), centroids_(std::move(centroids)) {
  if (centroids_.rows() != 2 || centroids_.cols() != cd::kNumRoutes) {
    throw Error(fmt::format("aligner centroids must be (2, 9), got ({}, {})", centroids_.rows(), centroids_.cols()));
  }
  if (!(config_.temperature > 0) || !(config_.match_radius > 0) || !(config_.signature_scale > 0)) {
    throw Error("aligner temperature, match radius and signature scale must be positive");
  }
  net_ = nn::Mlp({.input = encoder_.dimension(),
                  .hidden = config_.hidden,
                  .output = 2,
                  .hidden_layers = config_.hidden_layers,
                  .layer_norm = true});
  net_.reserve(kPredictBatch);
  features_.resize(encoder_.dimension(), 1);
  output_.resize(2, 1);
}

void Aligner::init(Rng& rng) { net_.init(rng); }

nn::Matrix Aligner::wall_a_prototypes() const {
  nn::Matrix p(1, cd::kNumDoorsPerWall);
  for (int a = 0; a < cd::kNumDoorsPerWall; ++a) {
    p(0, a) = (centroids_(0, 3 * a) + centroids_(0, 3 * a + 1) + centroids_(0, 3 * a + 2)) / 3.0f;
  }
  return p;
}

void Aligner::output_to_signature(nn::MatrixRef mu, const nn::ConstMatrixRef& output) const {
  mu = (config_.signature_scale * output.array() + config_.signature_center).matrix();
}

void Aligner::project(nn::MatrixRef mu, const nn::ConstMatrixRef& features) {
  net_.predict(mu, features);
  mu = (config_.signature_scale * mu.array() + config_.signature_center).matrix();
}

Match Aligner::match(std::string_view instruction) {
  Match m;
  m.instruction = printable_text(instruction);
  m.analysis = encoder_.analyze(instruction);
  const Analysis& a = m.analysis;
  m.one_door = a.colors.size() == 1;
  if (!a.tokens.empty()) {
    encoder_.encode(features_.col(0), a);
    project(output_, features_);
    m.has_signature = true;
    m.signature = {output_(0, 0), output_(1, 0)};
    std::vector<double> logits;
    for (int r = 0; r < cd::kNumRoutes; ++r) {
      const float dx = m.signature[0] - centroids_(0, r), dy = m.signature[1] - centroids_(1, r);
      const float distance = m.one_door ? std::abs(dx) : std::sqrt(dx * dx + dy * dy);
      m.scores.push_back({r, distance, 0.0f});
      logits.push_back(-static_cast<double>(distance) * distance / config_.temperature);
    }
    const double top = *std::max_element(logits.begin(), logits.end());
    double sum = 0;
    for (double l : logits) sum += std::exp(l - top);
    for (int r = 0; r < cd::kNumRoutes; ++r) {
      m.scores[static_cast<size_t>(r)].probability =
          static_cast<float>(std::exp(logits[static_cast<size_t>(r)] - top) / sum);
    }
  }
  if (a.rejection != Rejection::kNone) {
    m.rejection = a.rejection;
    m.reason = a.reason;
    return m;
  }
  const std::vector<RouteScore> nearest = m.nearest(cd::kNumRoutes);
  const RouteScore& best = nearest.front();
  if (best.distance > config_.match_radius) {
    m.rejection = Rejection::kNoMatch;
    m.reason = fmt::format(
        "the instruction's signature ({:.2f}, {:.2f}) is {:.2f} cells from the nearest route "
        "prototype (route {}: {}); at most {:.2f} is accepted",
        m.signature[0], m.signature[1], best.distance, best.route, route_doors(best.route), config_.match_radius);
    return m;
  }
  if (m.one_door) {
    const int door = static_cast<int>(cd::route_color_a(best.route));
    if (door != a.colors[0]) {
      m.rejection = Rejection::kInconsistent;
      m.reason = fmt::format("the nearest wall-A door is {} but the instruction names {}",
                             cd::color_name(cd::route_color_a(best.route)),
                             cd::color_name(static_cast<cd::Color>(a.colors[0])));
      return m;
    }
    m.routes = {3 * door, 3 * door + 1, 3 * door + 2};
    m.lateral_targets = std::array<float, 2>{wall_a_prototypes()(0, door), kNaN};
  } else {
    if (!same_colors(best.route, a.colors)) {
      m.rejection = Rejection::kInconsistent;
      m.reason = fmt::format("the nearest route prototype is route {} ({}) but the instruction names {} and {}",
                             best.route, route_doors(best.route), cd::color_name(static_cast<cd::Color>(a.colors[0])),
                             cd::color_name(static_cast<cd::Color>(a.colors[1])));
      return m;
    }
    m.routes = {best.route};
    m.lateral_targets = std::array<float, 2>{centroids_(0, best.route), centroids_(1, best.route)};
  }
  m.accepted = true;
  return m;
}

void Aligner::save_file(const std::string& path, const nlohmann::json& extra) const {
  nn::Checkpoint checkpoint;
  checkpoint.kind = kAlignerKind;
  checkpoint.metadata = extra.is_object() ? extra : nlohmann::json::object();
  checkpoint.metadata["encoder"] = to_json(encoder_.config());
  checkpoint.metadata["lexicon"] = encoder_.lexicon().to_json();
  checkpoint.metadata["aligner"] = to_json(config_);
  checkpoint.add("centroids", centroids_);
  net_.save(checkpoint, "aligner");
  nn::save_checkpoint(path, checkpoint);
}

Aligner Aligner::load_file(const std::string& path) {
  const nn::Checkpoint checkpoint = nn::load_checkpoint(path, kAlignerKind, "slgp train-lang");
  try {
    const nlohmann::json& meta = checkpoint.metadata;
    if (!meta.contains("encoder") || !meta.contains("lexicon") || !meta.contains("aligner")) {
      checkpoint.fail("the encoder, lexicon or aligner configuration is missing; " + checkpoint.retrain_hint());
    }
    Aligner aligner(encoder_config_from_json(meta.at("encoder")), Lexicon::from_json(meta.at("lexicon")),
                    aligner_config_from_json(meta.at("aligner")), checkpoint.get("centroids", 2, cd::kNumRoutes));
    aligner.net_.load(checkpoint, "aligner");
    aligner.metadata_ = meta;
    return aligner;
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
  return {{"set", m.name},
          {"instructions", m.instructions},
          {"correct", m.correct},
          {"wrong", m.wrong},
          {"rejected", m.rejected},
          {"accuracy", m.accuracy},
          {"mean_distance", m.mean_distance},
          {"max_distance", m.max_distance},
          {"rejections", m.rejections},
          {"failures", failures}};
}

MatchMetrics evaluate_matches(Aligner& aligner, const std::vector<Instruction>& instructions, const std::string& name) {
  MatchMetrics metrics;
  metrics.name = name;
  const nn::Matrix wall_a = aligner.wall_a_prototypes();
  double distance_sum = 0;
  for (const Instruction& in : instructions) {
    const Match m = aligner.match(in.text);
    ++metrics.instructions;
    std::string what;
    if (!m.accepted) {
      ++metrics.rejected;
      ++metrics.rejections[std::string(rejection_code(m.rejection))];
      what = fmt::format("rejected ({}): {}", rejection_code(m.rejection), m.reason);
    } else {
      const bool correct = in.one_door ? (m.one_door && m.routes.front() / 3 == in.color_a)
                                       : (!m.one_door && m.routes.front() == in.route);
      const float distance =
          in.one_door ? std::abs(m.signature[0] - wall_a(0, in.color_a))
                      : (Eigen::Vector2f(m.signature[0], m.signature[1]) - aligner.centroids().col(in.route)).norm();
      distance_sum += distance;
      metrics.max_distance = std::max(metrics.max_distance, static_cast<double>(distance));
      if (correct) {
        ++metrics.correct;
      } else {
        ++metrics.wrong;
        what = fmt::format("matched route {} ({}), expected {}", m.routes.front(), route_doors(m.routes.front()),
                           in.one_door ? std::string(cd::color_name(static_cast<cd::Color>(in.color_a))) + " at wall A"
                                       : fmt::format("route {} ({})", in.route, route_doors(in.route)));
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

AlignerTrainingResult train_aligner(const Corpus& corpus, const Lexicon& lexicon, const EncoderConfig& encoder,
                                    const AlignerConfig& config, const AlignerTrainConfig& train,
                                    const std::string& best_path, const nlohmann::json& provenance,
                                    const models::EpochFn& on_epoch, const CancelToken* cancel) {
  AlignerTrainingResult result;
  const std::vector<Demonstration> demos = make_demonstrations(train.demonstrations, train.seed ^ kDemoSalt);
  result.prototypes = route_prototypes(demos);
  Aligner aligner(encoder, lexicon, config, result.prototypes.centroids);
  Rng init_rng = Rng::stream(train.seed, kInitSalt);
  aligner.init(init_rng);

  const NoiseConfig noise{.typo_probability = train.typo_probability};
  const NoiseConfig typos{.typo_probability = 1.0};
  const auto train_set =
      generate_instructions(corpus, Split::kTrain, train.train_draws, noise, lexicon, train.seed ^ kTrainDrawSalt);
  const auto validation_set = generate_instructions(corpus, Split::kTrain, train.validation_draws, noise, lexicon,
                                                    train.seed ^ kValidationDrawSalt);
  const auto heldout_set = generate_instructions(corpus, Split::kHeldOut, train.heldout_draws, noise, lexicon,
                                                 train.seed ^ kHeldOutDrawSalt);
  const auto heldout_typo_set =
      generate_instructions(corpus, Split::kHeldOut, train.heldout_draws, typos, lexicon, train.seed ^ kTypoDrawSalt);
  EncodedSet train_encoded = encode_set(aligner.encoder(), train_set);
  EncodedSet validation_encoded = encode_set(aligner.encoder(), validation_set);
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
  extra["prototypes"] = to_json(result.prototypes);
  AlignerTrainer trainer(aligner, std::move(train_encoded), std::move(validation_encoded), train, best_path, extra);
  result.history =
      models::run_training(trainer, {}, {.max_epochs = train.epochs, .patience = train.patience}, on_epoch, {}, cancel);
  if (result.history.interrupted || result.history.best_epoch == 0) return result;

  Aligner best = Aligner::load_file(best_path);
  result.metrics.push_back(evaluate_matches(best, train_set, "train"));
  result.metrics.push_back(evaluate_matches(best, validation_set, "validation"));
  result.metrics.push_back(evaluate_matches(best, heldout_set, "heldout"));
  result.metrics.push_back(evaluate_matches(best, heldout_typo_set, "heldout_typos"));
  result.metrics.push_back(evaluate_rejections(
      best, negative_instructions(corpus, lexicon, train.negatives_per_kind, train.seed ^ kNegativeSalt)));
  return result;
}

std::string describe_matched_routes(const Match& m) {
  if (m.routes.empty()) return "";
  const int route = m.routes.front();
  const cd::Door& a = cd::door_with_color(cd::Wall::kA, cd::route_color_a(route));
  if (m.one_door) {
    return fmt::format("routes {}, {}, {}: the {} door at wall A (x {:.1f}), any door at wall B", m.routes[0],
                       m.routes[1], m.routes[2], cd::color_name(a.color), a.x_center);
  }
  const cd::Door& b = cd::door_with_color(cd::Wall::kB, cd::route_color_b(route));
  return fmt::format("route {}: the {} door at wall A (x {:.1f}), then the {} door at wall B (x {:.1f})", route,
                     cd::color_name(a.color), a.x_center, cd::color_name(b.color), b.x_center);
}

}  // namespace slgp::language
