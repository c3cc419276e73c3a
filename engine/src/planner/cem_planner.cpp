#include "slgp/engine/planner/cem_planner.h"

#include "slgp/engine/nn/cpu_features.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::planner {

// Rows per predicted state in rollouts_: (x, y, vx, vy).
constexpr int kState = 4;

namespace {
// Columns per classifier pass: large enough for efficient GEMMs, small enough
// for the activations to stay in cache (measured: 512 beats 256, 2048 and 6000).
constexpr int kClassifierChunk = 512;
// Columns per world-model pass (the rollout of one step runs in chunks of this many).
constexpr int kWorldModelChunk = 2048;
}  // namespace

Moments mixture_moments(double elite_mean, double elite_variance, double alpha, double prior_variance) {
  Moments m;
  m.mean = (1.0 - alpha) * elite_mean;
  m.variance = (1.0 - alpha) * (elite_variance + elite_mean * elite_mean) + alpha * prior_variance - m.mean * m.mean;
  return m;
}

CemPlanner::CemPlanner(std::string name, const CemParams& params, PlanningModels models)
    : ModelPlanner(std::move(name), std::move(models)), params_(params) {
  build_table();
}

CemPlanner::CemPlanner(const CemPlanner& other) : ModelPlanner(other), params_(other.params_), problem_(other.problem_) {
  build_table();
}

std::unique_ptr<Planner> CemPlanner::clone() const { return std::unique_ptr<Planner>(new CemPlanner(*this)); }

void CemPlanner::build_table() {
  table_ = ParamTable();
  CemParams& p = params_;
  table_.add("samples", &p.samples, 1, 100000, "N: trajectories sampled per iteration");
  table_.add("elites", &p.elites, 1, 100000, "K: elites refitted per iteration (K <= N)");
  table_.add("iterations", &p.iterations, 1, 1000, "iterations per planning call");
  table_.add("horizon", &p.horizon, 1, 500, "H: steps per trajectory");
  table_.add("alpha", &p.alpha, 0.0, 1.0, "mixture weight of the prior N(0, I) (0: plain CEM)");
  table_.add("min_std", &p.min_std, 1e-6, 10.0, "floor of every standard deviation");
  table_.add("safety_weight", &p.safety_weight, 0.0, 1000.0, "c_w: weight of 1 - min_t c in the cost");
  table_.add("tau", &p.tau, 0.0, 1.0, "safety threshold: safe set min_t c >= tau");
  table_.add("lateral_weight", &p.lateral_weight, 0.0, 1000.0, "lambda_x: lateral term without language");
  table_.add("language_weight", &p.language_weight, 0.0, 1000.0, "lambda_l: lateral term with language targets");
  table_.add("stage_from_prediction", &p.stage_from_prediction,
             "language stage from the predicted end y (SPEC 4) instead of the agent's current room");
  table_.add("elite_mode", &p.elite_mode, "soft: top-K by cost; hard/hybrid: safe samples first");
  table_.add("precision", &p.precision,
             "fp32, or bf16: the world model's and classifier's hidden layers with bf16 weights and inputs, "
             "FP32 sums (AVX512-BF16 only; opt-in: docs/BENCHMARKS.md)");
  table_.add("dropout_masks", &p.dropout_masks, 0, 64, "M: MC-dropout masks per sample (rce)");
  table_.add("kappa", &p.kappa, 0.0, 100.0, "rce: cost = mean + kappa * std over masks");
  table_.add("prior_std", &p.prior_std, 1e-3, 100.0, "std of the initial distribution and the mixture prior");
  table_.add("warm_start", &p.warm_start, "start from the previous plan shifted by one step");
  table_.add("exact_mixture", &p.exact_mixture,
             "sample the mixture itself (round(alpha N) from the prior) instead of its moment-matched Gaussian");
  table_.add("noise_correlation", &p.noise_correlation, 0.0, 0.999,
             "AR(1) correlation of sampling noise across steps (0: i.i.d., the paper)");
  table_.add("route_cost", &p.route_cost,
             "terminal cost: the route field (cost-to-go through the route's doors) instead of (y - y*)^2 + lateral");
  table_.add("route_weight", &p.route_weight, 0.0, 1000.0, "w_r: weight of the route field (cells of travel)");
  table_.add("clearance_weight", &p.clearance_weight, 0.0, 100.0,
             "route field: extra cost per cell travelled next to a wall");
  table_.add("unsafe_weight", &p.unsafe_weight, 0.0, 1000.0,
             "route field: extra cost per cell travelled in a wall-adjacent cell (prefers fully safe corridors)");
  table_.add("auto_route", &p.auto_route, "without an instruction, follow the doors of the shortest route");
  table_.add("safety_sum", &p.safety_sum,
             "safety term c_w * sum_t gamma^t (1 - c_t) (expected unsafe steps) instead of c_w (1 - min_t c)");
  table_.add("safety_discount", &p.safety_discount, 0.0, 1.0, "gamma of the summed safety term");
  table_.add("action_rate_weight", &p.action_rate_weight, 0.0, 1000.0,
             "w_a: weight of sum_t |z_t - z_{t-1}|^2 (z_{-1}: the previous plan's first control)");
  table_.add("execute_mean", &p.execute_mean, "execute the elite mean's first control instead of the best sample's");
  table_.add("stall_steps", &p.stall_steps, 0, 100000,
             "never stuck: planning calls without stall_progress cells of route-field progress before the "
             "safety weight is halved (0: off)");
  table_.add("stall_progress", &p.stall_progress, 0.0, 100.0,
             "never stuck: route-field cells the agent must descend over stall_steps planning calls");
  table_.add("wall_weight", &p.wall_weight, 0.0, 1000.0,
             "route field: cost per predicted step whose disc overlaps a wall cell of the map (0: off)");
  table_.add("latent_prior_weight", &p.latent_prior_weight, 0.0, 1000.0,
             "w_z: weight of sum_t |z_t|^2 / 2 (the VAE prior), keeps plans where the world model was trained");
}

void CemPlanner::apply_precision() {
  const bool bf16 = params_.precision == Precision::kBf16;
  if (bf16 && !nn::bf16_available()) {
    throw Error(fmt::format("precision=bf16 needs AVX512-BF16, which this CPU ({}) lacks: use precision=fp32",
                            nn::cpu_model()));
  }
  // The planner's own copies of the networks; packing happens once per switch.
  for (nn::Mlp* net : {&models_.world_model.decoder(), &models_.classifier.network().net()}) {
    if (net->bf16() != bf16) net->set_bf16(bf16);
  }
}

void CemPlanner::validate() const {
  const CemParams& p = params_;
  if (p.samples < 1) throw Error(fmt::format("samples must be at least 1 (got {})", p.samples));
  if (p.elites < 1 || p.elites > p.samples) {
    throw Error(fmt::format("elites must be between 1 and samples = {} (got {})", p.samples, p.elites));
  }
  if (p.horizon < 1) throw Error(fmt::format("horizon must be at least 1 (got {})", p.horizon));
  if (p.iterations < 1) throw Error(fmt::format("iterations must be at least 1 (got {})", p.iterations));
  if (!(p.alpha >= 0.0f && p.alpha <= 1.0f)) {
    throw Error(fmt::format("alpha must be in [0, 1] (got {})", p.alpha));
  }
  if (!(p.min_std > 0.0f)) throw Error(fmt::format("min_std must be positive (got {})", p.min_std));
  if (!(p.tau >= 0.0f && p.tau <= 1.0f)) {
    throw Error(fmt::format("tau must be in [0, 1] (got {})", p.tau));
  }
  if (p.dropout_masks < 0) throw Error(fmt::format("dropout_masks must be >= 0 (got {})", p.dropout_masks));
  if (p.dropout_masks > 0 && !models_.dropout_world_model) {
    throw Error("dropout_masks > 0 needs the MC-dropout world model (wm/world_model_dropout.ckpt); "
                "train it with `slgp train-wm --dropout 0.1`");
  }
  if (!(p.prior_std > 0.0f)) throw Error(fmt::format("prior_std must be positive (got {})", p.prior_std));
}

int64_t CemPlanner::working_set_bytes() const {
  // The buffers allocate() sizes, in floats: distributions and controls,
  // rollouts, classifier inputs and outputs over the horizon, per-sample
  // costs, and the world models' batch buffers (a few hidden-wide matrices).
  const int64_t d = int64_t{control_dim()} * params_.horizon;
  const int64_t n = params_.samples, h = params_.horizon;
  const int64_t c = n * std::max(1, params_.dropout_masks);
  const int64_t hidden = models_.world_model.config().hidden;
  int64_t floats = 4 * d + d * n * 2 + (c > n ? d * c : 0);  // 4 distribution vectors, controls, the report's copy
  const int64_t classifier_input = models_.classifier.network().input_dim();
  floats += kState * (h + 1) * (c + n) + (classifier_input + 1) * h * c + 3 * c + 10 * n;
  floats += 8 * hidden * std::min<int64_t>(c, kWorldModelChunk) * (models_.dropout_world_model ? 2 : 1);
  return floats * static_cast<int64_t>(sizeof(float));
}

void CemPlanner::allocate() {
  const int d = control_dim() * params_.horizon;
  const int n = params_.samples;
  masks_ = std::max(1, params_.dropout_masks);
  const int c = n * masks_;
  const int h = params_.horizon;
  mean_.resize(d, 1);
  std_.resize(d, 1);
  fit_mean_.resize(d, 1);
  fit_std_.resize(d, 1);
  controls_.resize(d, n);
  if (masks_ > 1) rollout_controls_.resize(d, c);
  rollouts_.resize(kState * (h + 1), c);
  classifier_input_.resize(models_.classifier.network().input_dim(), static_cast<Eigen::Index>(h) * c);
  classifier_output_.resize(1, static_cast<Eigen::Index>(h) * c);
  min_safety_.resize(static_cast<size_t>(c));
  unsafe_sum_.resize(static_cast<size_t>(c));
  task_cost_.resize(static_cast<size_t>(n));
  // The world models predict in chunks of their reserved batch: a bounded
  // chunk keeps their (training-sized) buffers small at any sample count.
  models_.world_model.reserve(std::min(c, kWorldModelChunk));
  if (models_.dropout_world_model) models_.dropout_world_model->reserve(std::min(c, kWorldModelChunk));
  models_.classifier.network().net().reserve(std::min(h * c, kClassifierChunk));
  IterationReport& r = report_;
  r.samples = n;
  r.elites = params_.elites;
  r.horizon = h;
  r.control_dim = control_dim();
  r.controls.resize(d, n);
  r.rollouts.resize(kState * (h + 1), n);
  for (auto* v : {&r.cost, &r.goal_cost, &r.lateral_cost, &r.safety_cost, &r.smoothness_cost, &r.min_safety}) {
    v->resize(n);
  }
  r.mean_before.resize(d, 1);
  r.std_before.resize(d, 1);
  r.mean_after.resize(d, 1);
  r.std_after.resize(d, 1);
}

void CemPlanner::reset_episode() {
  best_.valid = false;
  route_.reset();
  route_from_.reset();
  previous_control_.resize(0);
  field_history_.clear();
  history_route_.reset();
  safety_scale_ = 1.0f;
}

void CemPlanner::update_stall() {
  if (!params_.route_cost || params_.stall_steps <= 0 || !field_) {
    safety_scale_ = 1.0f;
    return;
  }
  // Another goal or route starts the count again.
  if (history_route_ != route_ || history_goal_x_ != problem_.goal_x || history_goal_y_ != problem_.goal_y) {
    field_history_.clear();
    history_route_ = route_;
    history_goal_x_ = problem_.goal_x;
    history_goal_y_ = problem_.goal_y;
    safety_scale_ = 1.0f;
  }
  field_history_.push_back((*field_)(problem_.state.x, problem_.state.y));
  const size_t window = static_cast<size_t>(params_.stall_steps) + 1;
  if (field_history_.size() < window) return;
  const float progress = field_history_.front() - field_history_.back();
  if (progress < params_.stall_progress) {
    safety_scale_ = std::max(0.125f, 0.5f * safety_scale_);
    field_history_.clear();  // the next halving waits for another window
  } else {
    safety_scale_ = 1.0f;
    field_history_.erase(field_history_.begin());
  }
}

void CemPlanner::begin(const PlanningProblem& problem, Rng&) {
  validate();
  apply_precision();
  if (problem.lateral_targets && static_cast<int>(problem.lateral_targets->size()) != models_.maze.wall_count()) {
    throw Error(fmt::format("{} lateral targets for a map with {} walls ({}): one target per wall",
                            problem.lateral_targets->size(), models_.maze.wall_count(), models_.maze.name()));
  }
  const Plan previous = best_;
  previous_control_.resize(0);
  if (previous.valid && previous.controls.rows() == control_dim()) previous_control_ = executed_control();
  const int old_d = static_cast<int>(mean_.rows());
  const int old_c = static_cast<int>(rollouts_.cols());
  problem_ = problem;
  if (old_d != control_dim() * params_.horizon || old_c != params_.samples * std::max(1, params_.dropout_masks) ||
      controls_.cols() != params_.samples) {
    allocate();
  }
  mean_.setZero();
  std_.setConstant(params_.prior_std);
  fit_mean_ = mean_;
  fit_std_ = std_;
  const int d = control_dim();
  update_route();
  update_stall();
  if (params_.warm_start && previous.valid && previous.controls.rows() == d &&
      previous.controls.cols() == params_.horizon) {
    for (int t = 0; t + 1 < params_.horizon; ++t) mean_.middleRows(t * d, d) = previous.controls.col(t + 1);
    fit_mean_ = mean_;
  }
  iteration_ = 0;
  best_.valid = false;
  best_.latent = latent_controls();
  best_.cost = std::numeric_limits<float>::infinity();
  best_.controls.resize(d, params_.horizon);
  best_.states.resize(kState, params_.horizon + 1);
}

float CemPlanner::lateral_target(float predicted_y) const {
  if (!problem_.lateral_targets) return problem_.goal_x;
  // From the agent's room by default: staged by ŷ_H, a plan that crosses wall A
  // anywhere is already scored against the wall-B target (see docs/LANGUAGE.md).
  const float y = params_.stage_from_prediction ? predicted_y : problem_.state.y;
  const std::vector<maze::Wall>& walls = models_.maze.walls();
  for (size_t w = 0; w < walls.size(); ++w) {
    if (y >= static_cast<float>(walls[w].row) + 0.5f) continue;
    // The first wall not yet crossed; a NaN target (a wall the instruction leaves free) means the goal's x.
    const float target = (*problem_.lateral_targets)[w];
    return std::isnan(target) ? problem_.goal_x : target;
  }
  return problem_.goal_x;
}

void CemPlanner::update_route() {
  if (!params_.route_cost) {
    route_.reset();
    field_.reset();
    door_targets_.reset();
    return;
  }
  const maze::State& s = problem_.state;
  const maze::Maze& maze = models_.maze;
  FieldParams fp;
  fp.clearance_weight = params_.clearance_weight;
  fp.unsafe_weight = params_.unsafe_weight;
  if (problem_.lateral_targets) {
    route_ = doors_from_targets(maze, *problem_.lateral_targets);
    route_from_.reset();
  } else if (params_.auto_route) {
    // Chosen once per episode: again only for a new goal or when the agent
    // jumped (a reset), not while it walks, so the route does not dither.
    const bool same_goal = field_ && field_->goal_x() == problem_.goal_x && field_->goal_y() == problem_.goal_y;
    const bool walked = route_from_ && std::hypot(s.x - route_from_->x, s.y - route_from_->y) < 1.0f;
    if (!(route_ && same_goal && walked)) {
      route_ = choose_route(maze, s.x, s.y, problem_.goal_x, problem_.goal_y, fp);
    }
    route_from_ = s;
  } else {
    route_ = DoorChoice(static_cast<size_t>(maze.wall_count()), kAnyDoor);
    route_from_.reset();
  }
  if (!field_ || !field_->matches(maze, problem_.goal_x, problem_.goal_y, *route_, fp)) {
    field_.emplace(maze, problem_.goal_x, problem_.goal_y, *route_, fp);
  }
  door_targets_ = route_door_targets();
}

Eigen::VectorXf CemPlanner::executed_control() const {
  const int d = control_dim();
  if (params_.execute_mean && fit_mean_.rows() >= d && iteration_ > 0) return fit_mean_.topRows(d).col(0);
  return best_.controls.col(0);
}

double CemPlanner::crossing_cost(Eigen::Index col, const LateralTargets& targets) const {
  // Squared offset from that wall's target of every predicted upward entry
  // (x interpolated) into the wall-adjacent row below a wall and into the
  // wall's row itself: approaching the wall, or entering another door's
  // opening, away from the instructed door is what must cost.
  double cost = 0;
  for (int t = 0; t < params_.horizon; ++t) {
    const float y0 = rollouts_(kState * t + 1, col), y1 = rollouts_(kState * (t + 1) + 1, col);
    for (size_t w = 0; w < targets.size(); ++w) {
      const float target = targets[w];
      if (std::isnan(target)) continue;
      const float row = static_cast<float>(models_.maze.walls()[w].row);
      for (const float line : {row - 1.0f, row}) {
        if (!(y0 < line && y1 >= line)) continue;
        const float x0 = rollouts_(kState * t, col), x1 = rollouts_(kState * (t + 1), col);
        const float x = x0 + (line - y0) / (y1 - y0) * (x1 - x0);
        cost += (x - target) * (x - target);
      }
    }
  }
  return cost;
}

int CemPlanner::wall_steps(Eigen::Index col) const {
  int steps = 0;
  for (int t = 1; t <= params_.horizon; ++t) {
    steps += models_.maze.disc_overlaps_wall(rollouts_(kState * t, col), rollouts_(kState * t + 1, col)) ? 1 : 0;
  }
  return steps;
}

void CemPlanner::rollout(Rng& rng) {
  const int h = params_.horizon;
  const int latent = control_dim();
  const Eigen::Index c = rollouts_.cols();
  const nn::Matrix& controls = masks_ > 1 ? rollout_controls_ : controls_;
  if (masks_ > 1) {
    for (int m = 0; m < masks_; ++m) rollout_controls_.middleCols(m * params_.samples, params_.samples) = controls_;
  }
  const maze::State& s0 = problem_.state;
  rollouts_.topRows(kState).colwise() = Eigen::Vector4f(s0.x, s0.y, s0.vx, s0.vy);
  models::WorldModel& wm = masks_ > 1 ? *models_.dropout_world_model : models_.world_model;
  models::StateLatentNetwork& clf = models_.classifier.network();
  // The classifier reads the state as the world model does (always, for models
  // trained together): each predicted state's input (its features on the
  // map, for map-general models) is computed once and fed to both.
  const bool shared_input = clf.state_input().same_as(wm.state_input());
  const int input = clf.state_input().dim();
  for (int t = 0; t < h; ++t) {
    throw_if_cancelled();
    const auto s = rollouts_.middleRows(kState * t, kState);
    const auto z = controls.middleRows(t * latent, latent);
    auto x = classifier_input_.middleCols(t * c, c);
    Rng* masks_rng = masks_ > 1 ? &rng : nullptr;
    if (shared_input) {
      clf.make_input(x, s, z);
      wm.predict_next_from_input(rollouts_.middleRows(kState * (t + 1), kState), x.topRows(input), s, z, masks_rng);
    } else {
      wm.predict_next(rollouts_.middleRows(kState * (t + 1), kState), s, z, masks_rng);
      clf.make_input(x, s, z);
    }
    // The classifier on step t while its input is in cache; a step at a time
    // also keeps every stretch between cancellation checks short at any size
    // (each column's logit does not depend on how the columns are split).
    clf.net().predict(classifier_output_.middleCols(t * c, c), x);
  }
  // min over t of sigmoid(logit) = sigmoid(min over t of logit).
  for (Eigen::Index col = 0; col < c; ++col) {
    float lowest = classifier_output_(0, col);
    for (int t = 1; t < h; ++t) lowest = std::min(lowest, classifier_output_(0, t * c + col));
    min_safety_[static_cast<size_t>(col)] = 1.0f / (1.0f + std::exp(-lowest));
  }
  if (params_.safety_sum) {
    // Σ_t γ^t (1 − σ(logit_t)) = Σ_t γ^t σ(−logit_t).
    for (Eigen::Index col = 0; col < c; ++col) {
      float sum = 0, discount = 1;
      for (int t = 0; t < h; ++t) {
        sum += discount / (1.0f + std::exp(classifier_output_(0, t * c + col)));
        discount *= params_.safety_discount;
      }
      unsafe_sum_[static_cast<size_t>(col)] = sum;
    }
  }
}

const IterationReport& CemPlanner::iterate(Rng& rng) {
  const auto start = std::chrono::steady_clock::now();
  if (iteration_ == 0 && best_.controls.cols() != params_.horizon) {
    throw Error("iterate() called before begin()");
  }
  IterationReport& r = report_;
  r.iteration = ++iteration_;
  r.threshold = params_.tau;
  r.mean_before = mean_;
  r.std_before = std_;
  sample_controls(rng);
  rollout(rng);
  score_samples();
  select_elites();
  refit_distribution();
  keep_best();
  r.controls = controls_;
  r.rollouts = rollouts_.leftCols(params_.samples);
  r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return r;
}

void CemPlanner::sample_controls(Rng& rng) {
  const CemParams& p = params_;
  const int n = p.samples, h = p.horizon, dim = control_dim();
  const float rho = p.noise_correlation;
  const float innovation = std::sqrt(1.0f - rho * rho);
  // exact_mixture after the first iteration: the first round(α N) samples
  // come from the prior N(0, σ0²), the rest from the elite fit (stratified
  // sampling of the mixture, so the prior's share is exact in every batch).
  const bool components = p.exact_mixture && iteration_ > 1;
  const int from_prior = components ? static_cast<int>(std::lround(p.alpha * n)) : 0;
  const nn::Matrix& mu = components ? fit_mean_ : mean_;
  const nn::Matrix& sigma = components ? fit_std_ : std_;
  // One standard normal per control, drawn in bulk, used in the order
  // sample, dimension, time step.
  normal_draws_.resize(static_cast<size_t>(n) * dim * h);
  rng.fill_normal(normal_draws_);
  const float* draw = normal_draws_.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool prior_sample = i < from_prior;
    for (int k = 0; k < dim; ++k) {
      float noise = *draw++;
      for (int t = 0; t < h; ++t) {
        if (t > 0 && rho > 0.0f) noise = rho * noise + innovation * *draw++;
        else if (t > 0) noise = *draw++;
        const Eigen::Index row = t * dim + k;
        controls_(row, i) = prior_sample ? p.prior_std * noise : mu(row, 0) + sigma(row, 0) * noise;
      }
    }
  }
}

std::optional<LateralTargets> CemPlanner::route_door_targets() const {
  if (!params_.route_cost || !route_ ||
      std::all_of(route_->begin(), route_->end(), [](int slot) { return slot == kAnyDoor; })) {
    return std::nullopt;
  }
  LateralTargets targets(route_->size());
  for (size_t w = 0; w < targets.size(); ++w) {
    const int slot = (*route_)[w];
    targets[w] = slot == kAnyDoor ? std::numeric_limits<float>::quiet_NaN()
                                  : models_.maze.door(static_cast<int>(w), slot).x_center();
  }
  return targets;
}

double CemPlanner::action_rate(int i) const {
  const int h = params_.horizon, dim = control_dim();
  double sum = 0;
  for (int t = 0; t < h; ++t) {
    if (t == 0 && previous_control_.size() != dim) continue;
    for (int k = 0; k < dim; ++k) {
      const float before = t == 0 ? previous_control_(k) : controls_((t - 1) * dim + k, i);
      const float diff = controls_(t * dim + k, i) - before;
      sum += diff * diff;
    }
  }
  return sum;
}

void CemPlanner::score_samples() {
  const CemParams& p = params_;
  IterationReport& r = report_;
  const int n = p.samples;
  // Costs (mean + κ·std over masks for rce).
  const int final_row = kState * p.horizon;
  // route_cost: the crossing cost pays for entering a wall's row away from the route's door centre.
  const std::optional<LateralTargets>& door_targets = door_targets_;
  for (int i = 0; i < n; ++i) {
    double sum = 0, sum2 = 0, goal = 0, lateral = 0, safety = 0, task = 0;
    // The smoothness terms depend on the controls alone, not on the mask.
    double smooth = 0;
    if (p.action_rate_weight > 0.0f) smooth += p.action_rate_weight * action_rate(i);
    if (p.latent_prior_weight > 0.0f) smooth += 0.5 * p.latent_prior_weight * controls_.col(i).squaredNorm();
    float lowest = 1.0f;
    for (int m = 0; m < masks_; ++m) {
      const Eigen::Index col = static_cast<Eigen::Index>(m) * n + i;
      const float x = rollouts_(final_row, col), y = rollouts_(final_row + 1, col);
      double g = 0, l = 0;
      if (p.route_cost) {
        g = p.route_weight * (*field_)(x, y);
        if (door_targets) l = p.language_weight * crossing_cost(col, *door_targets);
        if (p.wall_weight > 0.0f) l += p.wall_weight * wall_steps(col);
      } else {
        const float weight = problem_.lateral_targets ? p.language_weight : p.lateral_weight;
        g = (y - problem_.goal_y) * (y - problem_.goal_y);
        l = weight * (x - lateral_target(y)) * (x - lateral_target(y));
        if (problem_.lateral_targets) l += weight * crossing_cost(col, *problem_.lateral_targets);
      }
      const float ms = min_safety_[static_cast<size_t>(col)];
      const double s =
          p.safety_weight * safety_scale_ * (p.safety_sum ? unsafe_sum_[static_cast<size_t>(col)] : 1.0 - ms);
      const double j = g + l + s + smooth;
      sum += j;
      sum2 += j * j;
      goal += g;
      lateral += l;
      safety += s;
      task += g + l + smooth;
      lowest = std::min(lowest, ms);
    }
    const double mean_cost = sum / masks_;
    const double spread = masks_ > 1 ? std::sqrt(std::max(0.0, sum2 / masks_ - mean_cost * mean_cost)) : 0.0;
    const size_t k = static_cast<size_t>(i);
    r.cost[k] = static_cast<float>(mean_cost + p.kappa * spread);
    r.goal_cost[k] = static_cast<float>(goal / masks_);
    r.lateral_cost[k] = static_cast<float>(lateral / masks_);
    r.safety_cost[k] = static_cast<float>(safety / masks_);
    r.smoothness_cost[k] = static_cast<float>(smooth);
    task_cost_[k] = static_cast<float>(task / masks_ + p.kappa * spread);
    r.min_safety[k] = lowest;
  }
}

bool CemPlanner::cheaper(int a, int b) const {
  const std::vector<float>& cost = report_.cost;
  return cost[a] < cost[b] || (cost[a] == cost[b] && a < b);
}

void CemPlanner::select_elites() {
  const CemParams& p = params_;
  IterationReport& r = report_;
  const int n = p.samples, k_elites = p.elites;
  order_.resize(static_cast<size_t>(n));
  std::iota(order_.begin(), order_.end(), 0);
  auto by_cost = [&](int a, int b) { return cheaper(a, b); };
  auto by_task = [&](int a, int b) { return task_cost_[a] < task_cost_[b] || (task_cost_[a] == task_cost_[b] && a < b); };
  safe_.clear();
  unsafe_.clear();
  for (int i = 0; i < n; ++i) (r.min_safety[static_cast<size_t>(i)] >= p.tau ? safe_ : unsafe_).push_back(i);
  r.feasible = static_cast<int>(safe_.size());
  r.safe_mass = static_cast<double>(r.feasible) / n;
  r.fell_back = false;
  r.elite_indices.clear();
  if (p.elite_mode == EliteMode::kSoft) {
    std::partial_sort(order_.begin(), order_.begin() + k_elites, order_.end(), by_cost);
    r.elite_indices.assign(order_.begin(), order_.begin() + k_elites);
    return;
  }
  std::sort(safe_.begin(), safe_.end(), by_cost);
  const int from_safe = std::min<int>(k_elites, static_cast<int>(safe_.size()));
  r.elite_indices.assign(safe_.begin(), safe_.begin() + from_safe);
  if (from_safe == k_elites) return;
  r.fell_back = true;
  const int fill = k_elites - from_safe;
  if (p.elite_mode == EliteMode::kHard) {
    std::partial_sort(unsafe_.begin(), unsafe_.begin() + fill, unsafe_.end(), by_task);
  } else {
    std::partial_sort(unsafe_.begin(), unsafe_.begin() + fill, unsafe_.end(), by_cost);
  }
  r.elite_indices.insert(r.elite_indices.end(), unsafe_.begin(), unsafe_.begin() + fill);
}

void CemPlanner::refit_distribution() {
  const CemParams& p = params_;
  IterationReport& r = report_;
  const int k_elites = p.elites;
  // Fit the elites, then the moment-matched mixture with the prior.
  const float alpha = p.alpha;
  const float prior_var = p.prior_std * p.prior_std;
  for (Eigen::Index row = 0; row < controls_.rows(); ++row) {
    double sum = 0, sum2 = 0;
    for (int e : r.elite_indices) {
      const double v = controls_(row, e);
      sum += v;
      sum2 += v * v;
    }
    const double elite_mean = sum / k_elites;
    const double elite_var = std::max(0.0, sum2 / k_elites - elite_mean * elite_mean);
    const Moments mixed = mixture_moments(elite_mean, elite_var, alpha, prior_var);
    fit_mean_(row, 0) = static_cast<float>(elite_mean);
    fit_std_(row, 0) = std::max(p.min_std, static_cast<float>(std::sqrt(elite_var)));
    mean_(row, 0) = static_cast<float>(mixed.mean);
    std_(row, 0) = std::max(p.min_std, static_cast<float>(std::sqrt(std::max(0.0, mixed.variance))));
  }
  r.mean_after = mean_;
  r.std_after = std_;
}

void CemPlanner::keep_best() {
  IterationReport& r = report_;
  const int h = params_.horizon;
  const int best_i = *std::min_element(order_.begin(), order_.end(), [&](int a, int b) { return cheaper(a, b); });
  if (!best_.valid || r.cost[static_cast<size_t>(best_i)] < best_.cost) {
    best_.valid = true;
    best_.cost = r.cost[static_cast<size_t>(best_i)];
    best_.min_safety = r.min_safety[static_cast<size_t>(best_i)];
    best_.found_at_iteration = iteration_;
    const int latent = control_dim();
    for (int t = 0; t < h; ++t) best_.controls.col(t) = controls_.block(t * latent, best_i, latent, 1);
    for (int t = 0; t <= h; ++t) best_.states.col(t) = rollouts_.block(kState * t, best_i, kState, 1);
  }
  double elite_sum = 0;
  for (int e : r.elite_indices) elite_sum += r.cost[static_cast<size_t>(e)];
  r.elite_mean_cost = static_cast<float>(elite_sum / params_.elites);
  r.best_cost = best_.cost;
}

maze::Action CemPlanner::first_action(const maze::State& state) {
  if (!best_.valid) return {0.0f, 0.0f};
  const Eigen::Vector4f s(state.x, state.y, state.vx, state.vy);
  const nn::Matrix z = executed_control();
  nn::Matrix action(2, 1);
  models_.action_decoder.act(action, s, z);
  return {action(0, 0), action(1, 0)};
}

}  // namespace slgp::planner
