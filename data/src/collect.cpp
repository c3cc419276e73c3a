#include "slgp/data/collect.h"

#include <algorithm>
#include <cmath>
#include <atomic>
#include <vector>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/parallel.h"
#include "slgp/engine/rng.h"

namespace slgp::data {
namespace {

void validate(const CollectConfig& c) {
  if (c.transitions <= 0) throw Error(fmt::format("--transitions must be positive (got {})", c.transitions));
  if (c.episode_length <= 0) throw Error(fmt::format("--episode-length must be positive (got {})", c.episode_length));
  if (!(c.action_correlation >= 0.0f && c.action_correlation < 1.0f)) {
    throw Error(fmt::format("--action-correlation must be in [0, 1) (got {})", c.action_correlation));
  }
  if (!(c.action_scale > 0.0f && std::isfinite(c.action_scale))) {
    throw Error(fmt::format("--action-scale must be a positive finite number (got {})", c.action_scale));
  }
  if (!(c.validation_fraction >= 0.0f && c.validation_fraction < 1.0f)) {
    throw Error(fmt::format("--validation-fraction must be in [0, 1) (got {})", c.validation_fraction));
  }
  if (c.threads <= 0) throw Error(fmt::format("--threads must be positive (got {})", c.threads));
}

maze::State random_free_state(const maze::Maze& m, Rng& rng) {
  maze::State s;
  do {
    s.x = rng.uniform(0.0f, static_cast<float>(m.width()));
    s.y = rng.uniform(0.0f, static_cast<float>(m.height()));
  } while (m.disc_overlaps_wall(s.x, s.y));
  // Uniform in the disc of radius top speed.
  const float speed = m.top_speed() * std::sqrt(rng.uniform_float());
  const float angle = rng.uniform(0.0f, 2.0f * static_cast<float>(M_PI));
  s.vx = speed * std::cos(angle);
  s.vy = speed * std::sin(angle);
  return s;
}

// Fills transitions [begin, begin + length) with episode `e`.
void collect_episode(const maze::Maze& m, const CollectConfig& config, int64_t e, int64_t begin, int64_t length,
                     Dataset& d) {
  Rng rng = Rng::stream(config.seed, static_cast<uint64_t>(e));
  const float rho = config.action_correlation;
  const float innovation = config.action_scale * std::sqrt(1.0f - rho * rho);
  maze::State s = random_free_state(m, rng);
  float ax = config.action_scale * rng.normal();
  float ay = config.action_scale * rng.normal();
  for (int64_t t = 0; t < length; ++t) {
    if (t > 0) {
      ax = rho * ax + innovation * rng.normal();
      ay = rho * ay + innovation * rng.normal();
    }
    const maze::Action a{std::clamp(ax, -1.0f, 1.0f), std::clamp(ay, -1.0f, 1.0f)};
    const maze::StepResult r = m.step(s, a);
    const size_t k = static_cast<size_t>(begin + t);
    float* st = &d.state[k * 4];
    st[0] = s.x, st[1] = s.y, st[2] = s.vx, st[3] = s.vy;
    d.action[k * 2] = a.ax;
    d.action[k * 2 + 1] = a.ay;
    float* nx = &d.next_state[k * 4];
    nx[0] = r.next.x, nx[1] = r.next.y, nx[2] = r.next.vx, nx[3] = r.next.vy;
    d.safe[k] = r.safe;
    d.collision[k] = r.collision;
    d.episode[k] = static_cast<uint32_t>(e);
    s = r.next;
  }
}

}  // namespace

Dataset collect(const CollectConfig& config, const ProgressFn& progress, const CancelToken* cancel) {
  return collect(maze::bundled_colordoor(), config, progress, cancel);
}

Dataset collect(const maze::Maze& maze, const CollectConfig& config, const ProgressFn& progress,
                const CancelToken* cancel) {
  validate(config);
  Dataset d;
  d.config = config;
  d.map = {maze.name(), maze.hash()};
  d.resize(config.transitions);
  const int64_t length = config.episode_length;
  d.episode_count = (config.transitions + length - 1) / length;
  const int64_t validation_episodes =
      std::min<int64_t>(d.episode_count - 1, static_cast<int64_t>(std::llround(config.validation_fraction * d.episode_count)));
  d.train_count = std::min(config.transitions, (d.episode_count - validation_episodes) * length);

  // Workers take fixed chunks of episodes; each episode has its own RNG stream,
  // so the result does not depend on the number of workers.
  const int64_t chunk = std::max<int64_t>(1, 4096 / length);
  const int64_t chunks = (d.episode_count + chunk - 1) / chunk;
  std::atomic<int64_t> done_transitions{0};
  parallel_for(chunks, config.threads, [&](int64_t c, int worker) {
    if (cancel && cancel->cancelled()) return false;
    const int64_t first = c * chunk, last = std::min(d.episode_count, first + chunk);
    for (int64_t e = first; e < last; ++e) {
      const int64_t begin = e * length;
      const int64_t n = std::min(length, config.transitions - begin);
      collect_episode(maze, config, e, begin, n, d);
      done_transitions.fetch_add(n, std::memory_order_relaxed);
    }
    if (worker == 0 && progress) progress(done_transitions.load(), config.transitions);
    return true;
  });
  if (cancel && cancel->cancelled()) throw Cancelled("collection interrupted; nothing was written");
  if (progress) progress(config.transitions, config.transitions);
  return d;
}

Dataset collect_many(const std::vector<maze::Maze>& maps, const CollectConfig& config, const ProgressFn& progress,
                     const CancelToken* cancel) {
  validate(config);
  if (maps.empty()) throw Error("data over many maps needs at least one map");
  const auto count = static_cast<int64_t>(maps.size());
  if (config.transitions < 2 * config.episode_length * count) {
    throw Error(fmt::format("--transitions {} is too few for {} maps: each needs at least two episodes ({} transitions)",
                            config.transitions, count, 2 * config.episode_length));
  }
  std::vector<Dataset> parts;
  parts.reserve(maps.size());
  int64_t done = 0;
  for (int64_t k = 0; k < count; ++k) {
    CollectConfig c = config;
    c.transitions = config.transitions / count + (k < config.transitions % count ? 1 : 0);
    Rng seeds = Rng::stream(config.seed, static_cast<uint64_t>(k));
    c.seed = seeds.next_u64();
    const int64_t before = done;
    parts.push_back(collect(maps[static_cast<size_t>(k)], c,
                            progress ? ProgressFn([&](int64_t n, int64_t) { progress(before + n, config.transitions); })
                                     : ProgressFn(),
                            cancel));
    done += c.transitions;
  }
  // Every map's training part in map order, then every map's validation part;
  // episode ids renumbered so that no two maps share one.
  Dataset d;
  d.config = config;
  d.resize(config.transitions);
  int64_t at = 0;
  uint32_t episode_offset = 0;
  std::vector<uint32_t> offsets;
  for (const Dataset& p : parts) {
    offsets.push_back(episode_offset);
    episode_offset += static_cast<uint32_t>(p.episode_count);
  }
  auto copy = [&](const Dataset& p, size_t k, int64_t begin, int64_t n) {
    std::copy_n(p.state.begin() + begin * 4, n * 4, d.state.begin() + at * 4);
    std::copy_n(p.next_state.begin() + begin * 4, n * 4, d.next_state.begin() + at * 4);
    std::copy_n(p.action.begin() + begin * 2, n * 2, d.action.begin() + at * 2);
    std::copy_n(p.safe.begin() + begin, n, d.safe.begin() + at);
    std::copy_n(p.collision.begin() + begin, n, d.collision.begin() + at);
    for (int64_t t = 0; t < n; ++t) d.episode[static_cast<size_t>(at + t)] = p.episode[static_cast<size_t>(begin + t)] + offsets[k];
    at += n;
  };
  for (size_t k = 0; k < parts.size(); ++k) copy(parts[k], k, 0, parts[k].train_count);
  d.train_count = at;
  for (size_t k = 0; k < parts.size(); ++k) copy(parts[k], k, parts[k].train_count, parts[k].validation_count());
  d.episode_count = episode_offset;
  for (size_t k = 0; k < parts.size(); ++k) {
    const maze::Maze& m = maps[k];
    d.maps.push_back({.id = {m.name(), m.hash()},
                      .text = m.text(),
                      .train = parts[k].train_count,
                      .validation = parts[k].validation_count()});
  }
  d.map = map_set_id(d.maps);
  return d;
}

}  // namespace slgp::data
