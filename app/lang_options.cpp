#include "lang_options.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "command_runs.h"
#include "run_folder.h"
#include "slgp/engine/error.h"
#include "slgp/render/assets.h"

namespace slgp::app {
namespace {

namespace fs = std::filesystem;
constexpr const char* kAlignerFile = "aligner.ckpt";

// The per-user cache of aligners trained on a map's first use:
// $SLGP_CACHE, else $XDG_CACHE_HOME/slgp, else $HOME/.cache/slgp; empty when none is set.
fs::path cache_root() {
  if (const char* dir = std::getenv("SLGP_CACHE"); dir && *dir) return dir;
  if (const char* dir = std::getenv("XDG_CACHE_HOME"); dir && *dir) return fs::path(dir) / "slgp";
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "slgp";
  return {};
}

// A map without an aligner of its own gets one trained on its first use, at
// sizes that take seconds (larger batches, fewer draws and epochs than
// `slgp train-lang`'s defaults; docs/GENERAL_MODELS.md measures them), and
// kept in the cache under the map's name and hash. Trained into a temporary
// folder renamed when complete, so an interrupted training leaves nothing
// that looks finished.
std::string first_use_aligner(const maze::Maze& maze, const std::string& why_not) {
  const fs::path root = cache_root();
  if (root.empty()) {
    throw Error(fmt::format("no language aligner for the map '{}' ({}), and no cache folder to train one in (set "
                            "SLGP_CACHE or HOME); train one with `slgp train-lang --map FILE --out DIR` and pass --lang DIR",
                            maze.name(), why_not));
  }
  const fs::path folder = root / "aligners" / fmt::format("{}-{:016x}", maze.name(), maze.hash());
  const fs::path file = folder / kAlignerFile;
  if (fs::exists(file)) return file.string();
  const fs::path temporary = folder.string() + fmt::format(".tmp.{}", ::getpid());
  std::error_code ec;
  fs::remove_all(temporary, ec);
  fs::create_directories(temporary, ec);
  if (ec) throw Error(fmt::format("cannot create {} for the map's language aligner: {}", temporary.string(), ec.message()));
  const auto start = std::chrono::steady_clock::now();
  fmt::print(stderr, "the map '{}' has no language aligner: training one on its first use (a few seconds; kept in {})\n",
             maze.name(), folder.string());
  TrainLangOptions t;
  t.out = temporary.string();
  t.map = (temporary / "map.map").string();
  {
    std::ofstream map_file(t.map, std::ios::binary);
    map_file << maze.text();
    if (!map_file) throw Error(fmt::format("cannot write {}", t.map));
  }
  t.train = first_use_training();
  t.silent = true;
  try {
    run_train_lang(t, fmt::format("first use of the map '{}' (first_use_training)", maze.name()));
  } catch (...) {
    fs::remove_all(temporary, ec);
    throw;
  }
  fs::rename(temporary, folder, ec);
  if (ec && !fs::exists(file)) {  // another process may have finished first
    fs::remove_all(temporary, ec);
    throw Error(fmt::format("cannot move the trained aligner into {}", folder.string()));
  }
  fs::remove_all(temporary, ec);
  fmt::print(stderr, "trained in {:.1f} s: {}\n",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), file.string());
  return file.string();
}


}  // namespace

language::AlignerTrainConfig first_use_training() {
  language::AlignerTrainConfig t;
  t.batch = 256;
  t.learning_rate = 3e-3;
  t.train_draws = 8;
  t.patience = 10;
  t.epochs = 120;
  return t;
}

void LanguageOptions::add_to(CLI::App* command) {
  command->add_option("--lang", lang,
                      "Folder with the language aligner (aligner.ckpt); default RUN/lang when it has one, else "
                      "the bundled assets/models/lang");
}

std::string LanguageOptions::aligner_path(const std::string& run, const maze::Maze& maze) const {
  if (!lang.empty()) {
    const std::string path = lang + "/" + kAlignerFile;
    if (!fs::exists(path)) {
      throw Error(fmt::format("{} does not exist; train an aligner with `slgp train-lang --out {}`", path, lang));
    }
    return path;
  }
  if (!run.empty()) {
    const std::string path = RunFolder{run}.language() + "/" + kAlignerFile;
    if (fs::exists(path)) return path;
  }
  const render::BundledModelsLookup bundle = render::find_bundled_models(maze.name(), maze.hash());
  if (!bundle.models) return first_use_aligner(maze, bundle.why_not);
  const fs::path path = bundle.models->root / "lang" / kAlignerFile;
  if (!fs::exists(path)) throw Error(fmt::format("the bundled aligner {} is missing; restore assets/ from the repository", path.string()));
  return path.string();
}

std::string format_match(const language::Match& m, bool explain, const language::Aligner& aligner) {
  std::string out = fmt::format("instruction: {}\n", m.instruction);
  if (!m.analysis.tokens.empty()) {
    std::string read;
    for (const auto& t : m.analysis.tokens) read += (read.empty() ? "" : " ") + t.text;
    out += fmt::format("read as:     {}\n", read);
  }
  for (const auto& [typed, fixed] : m.analysis.corrections)
    out += fmt::format("corrected:   '{}' -> '{}'\n", typed, fixed);
  if (explain && !m.analysis.tokens.empty()) {
    out += "features:   ";
    for (const std::string& f : aligner.encoder().feature_strings(m.analysis)) out += " [" + f + "]";
    out += "\n";
  }
  const maze::Maze& maze = aligner.maze();
  const auto doors = [&](int route) { return maze.route_colors_text(route); };
  if (m.has_signature) {
    std::string mu;
    for (const float x : m.signature) mu += fmt::format("{}{:.2f}", mu.empty() ? "" : ", ", x);
    std::string walls;
    for (int w = 0; w < maze.wall_count(); ++w) walls += (w ? ", " : "") + maze::Maze::wall_name(w);
    out += fmt::format("signature:   mu = ({}){}\n", mu,
                       m.one_door ? fmt::format("  (one door: only the wall-{} coordinate counts)",
                                                maze::Maze::wall_name(m.wall))
                                  : "");
    const int width = std::max(14, 7 * maze.wall_count());
    out += fmt::format("{:>7}  {:<{}} {:>9} {:>12}\n", "route", "doors (" + walls + ")", width, "distance",
                       "probability");
    for (const auto& s : m.scores) {
      const bool matched = std::find(m.routes.begin(), m.routes.end(), s.route) != m.routes.end();
      out += fmt::format("{} {:>5}  {:<{}} {:>9.2f} {:>12.3f}\n", matched ? ">" : " ", s.route, doors(s.route), width,
                         s.distance, s.probability);
    }
  }
  if (m.accepted) {
    out += fmt::format("matched {}\n", language::describe_matched_routes(m, maze));
    if (m.constrained) {
      std::string constraints;
      for (const std::string& c : m.constraints) constraints += (constraints.empty() ? "" : "; ") + c;
      out += fmt::format("constraints: {}\n", constraints.empty() ? "none" : constraints);
    }
    const auto& t = *m.lateral_targets;
    std::string targets;
    for (size_t w = 0; w < t.size(); ++w) {
      if (std::isnan(t[w])) continue;
      targets += fmt::format("{}x {:.2f} below wall {}", targets.empty() ? "" : ", ", t[w],
                             maze::Maze::wall_name(static_cast<int>(w)));
    }
    out += fmt::format("lateral targets: {}; the goal's x elsewhere\n", targets);
  } else {
    out += fmt::format("rejected ({}): {}\n", language::rejection_code(m.rejection), m.reason);
    if (m.has_signature) {
      std::string nearest;
      for (const auto& s : m.nearest(3)) {
        nearest +=
            fmt::format("{}route {} ({}) at {:.2f}", nearest.empty() ? "" : "; ", s.route, doors(s.route), s.distance);
      }
      out += fmt::format("nearest candidates: {}\n", nearest);
    }
  }
  return out;
}

}  // namespace slgp::app
