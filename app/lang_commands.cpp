// `slgp train-lang` (demonstration prototypes, the corpus, the prototypical
// aligner and its metrics) and `slgp match` (one instruction against the 9
// route prototypes). The work happens in engine/language; this file parses
// flags, prints, and writes the metrics and manifest JSON.
#include <filesystem>
#include <iostream>
#include <iterator>
#include <memory>

#include <fmt/format.h>

#include "command_flags.h"
#include "cli_common.h"
#include "command_runs.h"
#include "commands.h"
#include "lang_options.h"
#include "map_option.h"
#include "run_folder.h"
#include "slgp/engine/error.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/models/model_map.h"
#include "slgp/render/assets.h"

namespace slgp::app {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

// Exit status of `slgp match` for a rejected instruction (0: matched, 1: an error).
constexpr int kRejectedExitCode = kExitRejectedInstruction;

std::string default_corpus() { return render::find_asset("language/templates.txt").parent_path().string(); }
std::string default_lexicon() { return render::find_asset("language/lexicon.json").string(); }

}  // namespace

// The held-out constraint instructions' line of the train-lang table, with the first failures.
void print_constraint_metrics(const language::ConstraintMetrics& c, size_t failures) {
  fmt::print("{:<14} {:>12} {:>8.2f}% exact sets ({} of {}), {:.2f}% of {} refusals right\n", "constraints",
             c.instructions, 100 * c.set_accuracy, c.exact_sets, c.sets, 100 * c.refusal_accuracy, c.refusals);
  for (size_t i = 0; i < c.failures.size() && i < failures; ++i) {
    fmt::print("    {}: {}\n", c.failures[i].first, c.failures[i].second);
  }
}

void run_train_lang(const TrainLangOptions& o, const std::string& command_line) {
  const std::string out = resolve_path(o.out, o.run, &RunFolder::language, "--out");
  const std::string corpus_dir = o.corpus.empty() ? default_corpus() : o.corpus;
  const std::string lexicon_path = o.lexicon.empty() ? default_lexicon() : o.lexicon;
  if (o.train.epochs < 1) throw Error(fmt::format("--epochs must be positive (got {})", o.train.epochs));
  if (o.train.train_draws < 1 || o.train.validation_draws < 1 || o.train.heldout_draws < 1) {
    throw Error("--draws, --validation-draws and --heldout-draws must be positive");
  }
  if (o.train.typo_probability < 0 || o.train.typo_probability > 1) {
    throw Error(fmt::format("--typo-probability must be in [0, 1] (got {})", o.train.typo_probability));
  }
  if (o.train.demonstrations.per_route < 1) throw Error("--demos-per-route must be positive");
  const language::Corpus corpus = language::load_corpus(corpus_dir);
  const language::Lexicon lexicon = language::Lexicon::load_file(lexicon_path);
  const maze::Maze maze = load_map(o.map);
  fs::create_directories(out);
  const std::string best_path = out + "/aligner.ckpt";
  if (!o.json && !o.silent) {
    fmt::print(
        "training the language aligner for the map '{}' ({} walls, {} routes): {} templates ({} train, {} held "
        "out) from {}, lexicon {}, {} hashed features, into {}\n",
        maze.name(), maze.wall_count(), maze.route_count(), corpus.templates.size(),
        corpus.count(language::Split::kTrain), corpus.count(language::Split::kHeldOut), corpus_dir, lexicon_path,
        o.encoder.dimension, out);
    std::fflush(stdout);
  }
  const json provenance = {{"command", command_line}, {"corpus_folder", corpus_dir}, {"lexicon_file", lexicon_path}};
  const bool quiet = o.json || o.silent;
  const language::AlignerTrainingResult r = language::train_aligner(
      corpus, lexicon, o.encoder, o.aligner, o.train, best_path, provenance,
      [quiet](const models::EpochRecord& e, const models::TrainingHistory&) {
        if (quiet) return;
        fmt::print("aligner epoch {:>3}  train {:.5f}  val {:.5f}{}  {}\n", e.epoch, e.train_loss, e.validation_loss,
                   e.improved ? " *" : "  ", format_duration(e.seconds));
        std::fflush(stdout);
      },
      &interrupt_token(), maze);
  if (r.history.interrupted) {
    throw Cancelled(r.history.best_epoch > 0
                        ? fmt::format("aligner training stopped; the best aligner so far (epoch {}) is in {}",
                                      r.history.best_epoch, best_path)
                        : std::string("aligner training stopped before the first epoch; nothing was written"));
  }
  json sets = json::array();
  for (const auto& m : r.metrics) sets.push_back(json(language::to_json(m)));
  const json history = {{"epochs", r.history.completed_epochs()},
                        {"best_epoch", r.history.best_epoch},
                        {"best_validation_loss", r.history.best_validation_loss},
                        {"stopped_early", r.history.stopped_early},
                        {"training_seconds", r.history.training_seconds},
                        {"curve", json(models::to_json(r.history))["epochs"]}};
  const json report = {{"command", command_line},
                       {"aligner_file", best_path},
                       {"corpus",
                        {{"folder", corpus_dir},
                         {"templates", corpus.templates.size()},
                         {"train_templates", corpus.count(language::Split::kTrain)},
                         {"heldout_templates", corpus.count(language::Split::kHeldOut)},
                         {"train_instructions", r.train_instructions},
                         {"validation_instructions", r.validation_instructions}}},
                       {"map", json(models::map_entry(maze))},
                       {"encoder", json(language::to_json(o.encoder))},
                       {"aligner", json(language::to_json(r.config))},
                       {"training", json(language::to_json(o.train))},
                       {"history", history},
                       {"prototypes", json(language::to_json(r.prototypes, maze))},
                       {"metrics", sets},
                       {"constraints", json(language::to_json(r.constraints))}};
  write_json_file(out + "/metrics.json", report);
  json summary = json::object();
  for (const auto& m : r.metrics) summary[m.name] = {{"instructions", m.instructions}, {"accuracy", m.accuracy}};
  summary["constraints"] = {{"instructions", r.constraints.instructions},
                            {"set_accuracy", r.constraints.set_accuracy},
                            {"refusal_accuracy", r.constraints.refusal_accuracy}};
  const json manifest = {{"what",
                          "the bundled language aligner g_psi (hashed bag-of-words features -> position "
                          "signature), see docs/LANGUAGE.md"},
                         {"command", command_line},
                         {"seed", o.train.seed},
                         {"corpus",
                          {{"templates", corpus.templates.size()},
                           {"train_templates", corpus.count(language::Split::kTrain)},
                           {"heldout_templates", corpus.count(language::Split::kHeldOut)},
                           {"train_instructions", r.train_instructions}}},
                         {"map", json(models::map_entry(maze))},
                         {"encoder", json(language::to_json(o.encoder))},
                         {"aligner", json(language::to_json(r.config))},
                         {"best_epoch", r.history.best_epoch},
                         {"metrics", summary}};
  write_json_file(out + "/manifest.json", manifest);
  if (o.silent) return;
  if (o.json) {
    print_json(report);
    return;
  }
  fmt::print("prototypes from {} demonstrations per route ({} discarded):", o.train.demonstrations.per_route,
             r.prototypes.discarded);
  for (int route = 0; route < maze.route_count(); ++route) {
    std::string centroid;
    for (Eigen::Index w = 0; w < r.prototypes.centroids.rows(); ++w) {
      centroid += fmt::format("{}{:.2f}", w ? ", " : "", r.prototypes.centroids(w, route));
    }
    fmt::print(" {}=({})", route, centroid);
  }
  fmt::print("\nbest epoch {} of {} (validation loss {:.5f})\n", r.history.best_epoch, r.history.completed_epochs(),
             r.history.best_validation_loss);
  fmt::print("{:<14} {:>12} {:>9} {:>7} {:>9} {:>14}\n", "set", "instructions", "accuracy", "wrong", "rejected",
             "max distance");
  for (const auto& m : r.metrics) {
    fmt::print("{:<14} {:>12} {:>8.2f}% {:>7} {:>9} {:>14.3f}\n", m.name, m.instructions, 100 * m.accuracy, m.wrong,
               m.rejected, m.max_distance);
    for (size_t i = 0; i < m.failures.size() && i < 3; ++i) {
      fmt::print("    {}: {}\n", m.failures[i].first, m.failures[i].second);
    }
  }
  print_constraint_metrics(r.constraints, 3);
  fmt::print("wrote {}, {}/metrics.json and {}/manifest.json\n", best_path, out, out);
}

namespace {

struct MatchOptions {
  std::string run, instruction, map;
  LanguageOptions language;
  bool json = false, explain = false;
  std::vector<float> from;  // x y of the agent, for "the door nearest to me"
  int held_out_constraints = 0;  // > 0: evaluate the aligner on that many draws of each held-out constraint template
  uint64_t seed = 0;
};

// `-` reads the instruction from standard input (at most a little more than
// the accepted length, so a huge input is rejected without reading it all).
std::string read_instruction(const std::string& argument) {
  if (argument != "-") return argument;
  const size_t limit = language::TextLimits{}.max_bytes + 1;
  std::string text;
  char buffer[4096];
  while (text.size() < limit && std::cin.read(buffer, sizeof buffer).gcount() > 0) {
    text.append(buffer, static_cast<size_t>(std::cin.gcount()));
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  return text;
}

void run_match(const MatchOptions& o, bool given) {
  if (!given && o.held_out_constraints == 0) {
    throw Error("give an instruction, e.g. slgp match \"go through the red door then the green door\"");
  }
  if (given && o.held_out_constraints > 0) throw Error("give an instruction or --held-out-constraints, not both");
  const maze::Maze maze = load_map(o.map);
  const std::string path = o.language.aligner_path(o.run, maze);
  if (!o.run.empty() && o.language.lang.empty() && path != RunFolder{o.run}.language() + "/aligner.ckpt") {
    fmt::print(stderr, "note: {} has no aligner; using {}\n", RunFolder{o.run}.language(), path);
  }
  language::Aligner aligner = language::Aligner::load_file(path, maze);
  if (o.held_out_constraints > 0) {
    const language::ConstraintMetrics c = language::evaluate_constraints(
        aligner, language::constraint_instructions(maze, o.held_out_constraints, o.seed));
    if (o.json) {
      json j = json(language::to_json(c));
      j["aligner"] = path;
      j["map"] = maze.name();
      print_json(j);
    } else {
      fmt::print("{} held-out constraint instructions on {}: exact sets {:.2f}% ({} of {}), refusals {:.2f}% ({} of {})\n",
                 c.instructions, maze.name(), 100 * c.set_accuracy, c.exact_sets, c.sets, 100 * c.refusal_accuracy,
                 c.correct_refusals, c.refusals);
      for (const auto& [family, counts] : c.by_family) {
        fmt::print("  {:<14} {:>4} of {:>4}\n", family, counts.second, counts.first);
      }
      for (const auto& [text, what] : c.failures) fmt::print("  failed: {}: {}\n", text, what);
    }
    return;
  }
  language::ReadingContext context;
  if (!o.from.empty()) {
    if (const auto problem = maze.position_problem(o.from[0], o.from[1])) {
      throw Error(fmt::format("--from {} {}: {}", o.from[0], o.from[1], *problem));
    }
    context = language::reading_context_at(maze, o.from[0], o.from[1]);
  }
  const language::Match m = aligner.match(read_instruction(o.instruction), context);
  if (o.json) {
    json j = json(language::to_json(m, aligner.maze()));
    j["aligner"] = path;
    if (o.explain && !m.analysis.tokens.empty()) j["features"] = aligner.encoder().feature_strings(m.analysis);
    print_json(j);
  } else {
    fmt::print("{}", format_match(m, o.explain, aligner));
  }
  std::fflush(stdout);
  if (!m.accepted) throw CLI::RuntimeError(kRejectedExitCode);
}

}  // namespace

void register_lang_commands(CLI::App& app) {
  {
    auto o = std::make_shared<TrainLangOptions>();
    auto* cmd = app.add_subcommand("train-lang", "Train the language aligner (prototypes, corpus, InfoNCE)");
    RunFlags::add_to(cmd, o->run, o->out, "lang");
    cmd->add_option("--corpus", o->corpus, "Folder with templates.txt and vocabulary.json (default: bundled)");
    cmd->add_option("--lexicon", o->lexicon, "Lexicon JSON (default: bundled assets/language/lexicon.json)");
    TrainFlags::add_to(cmd, o->train, "Seed of corpus draws, demonstrations and training");
    cmd->add_option("--anchor-weight", o->train.anchor_weight,
                    "Weight of the prototype anchor added to the InfoNCE loss (0: Eq. 3 alone)")
        ->capture_default_str();
    cmd->add_option("--draws", o->train.train_draws, "Instructions per train template and target")
        ->capture_default_str();
    cmd->add_option("--validation-draws", o->train.validation_draws, "Validation instructions per template and target")
        ->capture_default_str();
    cmd->add_option("--heldout-draws", o->train.heldout_draws, "Held-out instructions per template and target")
        ->capture_default_str();
    cmd->add_option("--typo-probability", o->train.typo_probability, "Chance that an instruction gets typos")
        ->capture_default_str();
    cmd->add_option("--demos-per-route", o->train.demonstrations.per_route, "Demonstrations per route")
        ->capture_default_str();
    cmd->add_option("--dimension", o->encoder.dimension, "Hashed feature buckets")->capture_default_str();
    cmd->add_option("--word-weight", o->encoder.word_weight, "Weight of word n-gram features (skeleton: 1)")
        ->capture_default_str();
    cmd->add_option("--binding-weight", o->encoder.binding_weight,
                    "Weight of the colour-marker binding features (cl:, cr:, cd:; skeleton: 1)")
        ->capture_default_str();
    cmd->add_option("--phrase-weight", o->encoder.phrase_weight,
                    "Weight of a colour and the wall marker of its phrase (cw:, features version 3)")
        ->capture_default_str();
    cmd->add_option("--features-version", o->encoder.features_version,
                    "Encoder feature strings (2: before wall phrases, 3: with them; docs/LANGUAGE.md)")
        ->capture_default_str()
        ->check(CLI::Range(2, 3));
    cmd->add_option("--hidden", o->aligner.hidden, "Hidden units of the aligner")->capture_default_str()
        ->check(CLI::Range(1, 4096));
    cmd->add_option("--temperature", o->aligner.temperature, "InfoNCE temperature tau_c (cells^2)")
        ->capture_default_str();
    cmd->add_option("--match-radius", o->aligner.match_radius,
                    "Largest accepted distance to a prototype (cells; default: 5/12 of the door spacing, 2.5 on "
                    "ColorDoor)");
    add_map_option(cmd, o->map);
    cmd->add_flag("--json", o->json, "Machine-readable output");
    cmd->callback([o, cmd] {
      std::string line = "slgp train-lang";
      for (const CLI::Option* opt : cmd->get_options()) {
        if (opt->count() == 0 || opt->get_name() == "--help") continue;
        line += " " + opt->get_name();
        if (opt->get_type_size() != 0) {
          for (const std::string& value : opt->results()) line += " " + value;
        }
      }
      run_train_lang(*o, line);
    });
  }
  {
    auto o = std::make_shared<MatchOptions>();
    auto* cmd = app.add_subcommand("match", "Match an instruction to the route prototypes (or reject it)");
    auto* instruction = cmd->add_option("instruction", o->instruction, "The instruction; '-' reads standard input");
    cmd->add_option("--run", o->run, "Run folder whose lang/ holds the aligner (default: the bundled one)");
    o->language.add_to(cmd);
    add_map_option(cmd, o->map);
    cmd->add_flag("--json", o->json, "Machine-readable output");
    cmd->add_flag("--explain", o->explain, "Also list the encoder's feature strings");
    cmd->add_option("--held-out-constraints", o->held_out_constraints,
                    "N: instead of one instruction, measure the aligner on N draws of each held-out constraint "
                    "template (exact sets, refusals; docs/LANGUAGE.md)")
        ->check(CLI::Range(1, 100000));
    cmd->add_option("--seed", o->seed, "Seed of --held-out-constraints' draws");
    cmd->add_option("--from", o->from, "X Y: where the agent is, for \"the door nearest to me\" (default: the start's centre)")
        ->expected(2)
        ->allow_extra_args(false);
    cmd->footer("Exit status: 0 matched, 3 rejected (the reason is printed), 1 on errors.");
    cmd->callback([o, instruction] { run_match(*o, instruction->count() > 0); });
  }
}

}  // namespace slgp::app
