// `slgp reproduce` (the phased pipeline of every table and figure of the
// paper, several seeds, resumable; `--emit-jobs` for a scheduler) and
// `slgp report DIR...` (merges seed folders into report.md, report.json and
// the figures). The pipeline lives in app/reproduce/.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "command_flags.h"
#include "cli_common.h"
#include "map_option.h"
#include "commands.h"
#include "reproduce/jobs.h"
#include "reproduce/pipeline.h"
#include "reproduce/report.h"
#include "reproduce/report_writer.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::app {
namespace {

namespace fs = std::filesystem;
namespace rp = reproduce;

std::vector<uint64_t> parse_seeds(const std::string& text) {
  std::vector<uint64_t> seeds;
  for (const std::string& item : split_list(text, "--seeds")) {
    size_t used = 0;
    unsigned long long v = 0;
    try {
      if (item.front() == '-') throw std::invalid_argument("negative");
      v = std::stoull(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size()) throw Error(fmt::format("--seeds expects comma-separated non-negative integers, got '{}'", item));
    if (std::find(seeds.begin(), seeds.end(), v) != seeds.end()) throw Error(fmt::format("--seeds lists {} twice", v));
    seeds.push_back(v);
  }
  if (seeds.empty()) throw Error("--seeds is empty");
  return seeds;
}

// A comma-separated list of planner methods from the registry, each once.
std::vector<std::string> parse_methods(const std::string& text, const std::string& option) {
  std::vector<std::string> methods;
  const std::vector<std::string> known = planner::method_names();
  for (const std::string& item : split_list(text, option)) {
    if (std::find(known.begin(), known.end(), item) == known.end()) {
      throw Error(fmt::format("{}: unknown method '{}' (known: {})", option, item, fmt::join(known, ", ")));
    }
    if (std::find(methods.begin(), methods.end(), item) != methods.end()) {
      throw Error(fmt::format("{} lists {} twice", option, item));
    }
    methods.push_back(item);
  }
  return methods;
}

struct ReproduceOptions {
  std::string out, seeds = "42,43,44", profile = "full", only, cells, map, table2_methods, route_methods;
  bool quick = false, emit_jobs = false, no_figures = false, dagger = false;
  int threads = 0;
};

void run_reproduce(const ReproduceOptions& o, bool profile_given) {
  if (o.quick && profile_given && o.profile != "quick") throw Error("--quick and --profile full contradict each other");
  rp::PipelineOptions p;
  p.out = o.out;
  p.seeds = parse_seeds(o.seeds);
  p.profile = rp::profile_named(o.quick ? "quick" : o.profile);
  if (!o.table2_methods.empty()) p.profile.table2_methods = parse_methods(o.table2_methods, "--table2-methods");
  if (!o.route_methods.empty()) p.profile.route_methods = parse_methods(o.route_methods, "--route-methods");
  p.threads = o.threads;
  p.dagger = o.dagger;
  p.map = o.map;
  if (!p.map.empty()) maze::Maze::load(p.map);  // a bad map fails here, before any work
  if (o.threads < 0) throw Error(fmt::format("--threads must be positive or 0 (got {})", o.threads));
  if (!o.only.empty()) p.phases = split_list(o.only, "--only");
  for (const std::string& phase : p.phases) rp::check_phase_name(phase);
  if (!o.cells.empty()) p.cells = split_list(o.cells, "--cells");
  if (!p.cells.empty() && std::find(p.phases.begin(), p.phases.end(), "ablations") == p.phases.end()) {
    throw Error("--cells selects ablation cells: give it with --only ablations");
  }
  if (o.emit_jobs) {
    const rp::EmittedJobs jobs = rp::emit_jobs(p, this_program());
    fmt::print("wrote {} commands in {} stages:\n", jobs.commands, jobs.files.size());
    for (const std::string& f : jobs.files) fmt::print("  {}\n", f);
    fmt::print("run each stage's lines in parallel (e.g. `parallel < FILE`), one stage after the other; see {}/jobs/README.md\n",
               o.out);
    return;
  }
  fs::create_directories(p.out);
  fmt::print("slgp reproduce: profile {}, seeds {}, into {}{}\n", p.profile.name, o.seeds, p.out,
             p.phases.empty() ? "" : fmt::format(" (only {})", o.only));
  std::fflush(stdout);
  const auto start = std::chrono::steady_clock::now();
  int run = 0, skipped = 0;
  for (size_t i = 0; i < p.seeds.size(); ++i) {
    const rp::SeedRunSummary s = rp::run_seed(p, p.seeds[i], static_cast<int>(i), static_cast<int>(p.seeds.size()));
    run += s.phases_run;
    skipped += s.phases_skipped;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("phases: {} run, {} skipped (already done), {}\n", run, skipped, format_duration(seconds));
  if (!p.phases.empty()) {
    fmt::print("only some phases were run: make the report with `slgp report {}` when every job is done\n", p.out);
    return;
  }
  std::vector<std::string> seed_dirs;
  for (uint64_t seed : p.seeds) seed_dirs.push_back(rp::seed_folder(p.out, seed));
  rp::write_report({.out = p.out, .seed_dirs = seed_dirs, .figures = !o.no_figures});
  // Seeds run as separate processes into one folder each write a report of
  // their own seeds: say how to merge them all.
  const size_t in_folder = rp::find_seed_folders({p.out}).size();
  if (in_folder > seed_dirs.size()) {
    fmt::print("{} holds {} seed folders and this report covers {}: `slgp report {}` merges them all\n", p.out,
               in_folder, seed_dirs.size(), p.out);
  }
}

struct ReportCommandOptions {
  std::vector<std::string> dirs;
  std::string out;
  bool no_figures = false;
};

void run_report(const ReportCommandOptions& o) {
  if (o.dirs.empty()) throw Error("give one or more folders made by `slgp reproduce`");
  const std::vector<std::string> seed_dirs = rp::find_seed_folders(o.dirs);
  const std::string out = o.out.empty() ? o.dirs.front() : o.out;
  fs::create_directories(out);
  rp::write_report({.out = out, .seed_dirs = seed_dirs, .figures = !o.no_figures});
}

}  // namespace

void register_reproduce_commands(CLI::App& app) {
  {
    auto o = std::make_shared<ReproduceOptions>();
    auto* cmd = app.add_subcommand("reproduce",
                                   "Reproduce every table and figure of the paper (phased, resumable, several seeds)");
    cmd->add_option("--out", o->out, "Output folder: DIR/seed-S/ per seed, DIR/report.md, DIR/figures/")->required();
    cmd->add_option("--seeds", o->seeds, "Comma-separated seeds (vary data, training and episodes)")
        ->capture_default_str();
    cmd->add_flag("--quick", o->quick, "The quick profile: small data, few epochs and episodes (minutes)");
    auto* profile = cmd->add_option("--profile", o->profile, "quick or full (the paper's sizes)")->capture_default_str();
    cmd->add_option("--only", o->only,
                    "Comma-separated phases to run (collect, wm, wm_dropout, clf, lang, calibrate, samplecomplexity, "
                    "evaluate, routes, safemass, ablations); no report is written");
    cmd->add_option("--cells", o->cells, "With --only ablations: comma-separated ablation cell keys");
    cmd->add_option("--table2-methods", o->table2_methods,
                    "Comma-separated methods of the evaluate phase (Table 2; default: the profile's eight)");
    cmd->add_option("--route-methods", o->route_methods,
                    "Comma-separated methods of the routes phase (route accuracy; default: the profile's eight)");
    add_threads_flag(cmd, o->threads);
    add_map_option(cmd, o->map);
    cmd->add_flag("--emit-jobs", o->emit_jobs,
                  "Write one independent command per (seed, phase or ablation cell) into DIR/jobs/ and exit");
    cmd->add_flag("--no-figures", o->no_figures, "Write the report without rendering figures");
    cmd->add_flag("--dagger", o->dagger,
                  "Add the DAgger phase: refine the classifier on planner data, then calibrate tau for it");
    cmd->footer("Re-running resumes: finished phases (DIR/seed-S/phases/*.json) are skipped; Ctrl-C loses only the "
                "phase in progress. See docs/REPRODUCE.md.");
    cmd->callback([o, profile] { run_reproduce(*o, profile->count() > 0); });
  }
  {
    auto o = std::make_shared<ReportCommandOptions>();
    auto* cmd = app.add_subcommand("report", "Merge reproduction folders into report.md, report.json and figures");
    cmd->add_option("dirs", o->dirs, "Folders made by `slgp reproduce` (or single seed folders)")->required();
    cmd->add_option("--out", o->out, "Where to write the report (default: the first folder)");
    cmd->add_flag("--no-figures", o->no_figures, "Do not render figures");
    cmd->callback([o] { run_report(*o); });
  }
}

}  // namespace slgp::app
