#include "lang_options.h"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "run_folder.h"
#include "slgp/engine/error.h"
#include "slgp/render/assets.h"

namespace slgp::app {
namespace {

namespace fs = std::filesystem;
constexpr const char* kAlignerFile = "aligner.ckpt";


}  // namespace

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
  if (!bundle.models) {
    throw Error(fmt::format("no language aligner for the map '{}': {}; train one with `slgp train-lang --map FILE "
                            "--out DIR` (or `slgp prepare --map FILE --out DIR`) and pass --lang DIR or --run",
                            maze.name(), bundle.why_not));
  }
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
