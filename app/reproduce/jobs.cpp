// Writes the job files of `slgp reproduce --emit-jobs`.
#include "jobs.h"

#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli_common.h"
#include "json_files.h"

namespace slgp::app::reproduce {
namespace {

namespace fs = std::filesystem;

// The --table2-methods / --route-methods a run chose, where they are not its profile's.
std::string method_lists(const Profile& p) {
  const Profile defaults = profile_named(p.name);
  std::string flags;
  if (p.table2_methods != defaults.table2_methods) flags += " --table2-methods " + fmt::format("{}", fmt::join(p.table2_methods, ","));
  if (p.route_methods != defaults.route_methods) flags += " --route-methods " + fmt::format("{}", fmt::join(p.route_methods, ","));
  return flags;
}

}  // namespace

EmittedJobs emit_jobs(const PipelineOptions& o, const std::string& program) {
  const std::string out = fs::absolute(o.out).string();
  const std::string base = fmt::format("{} reproduce --out {} --profile {}{}", shell_quoted(program), shell_quoted(out),
                                       o.profile.name, o.threads > 0 ? fmt::format(" --threads {}", o.threads) : "")
                           + (o.map.empty() ? std::string() : " --map " + shell_quoted(fs::absolute(o.map).string()))
                           + method_lists(o.profile);
  const std::string jobs_dir = out + "/jobs";
  std::string models, evaluation;
  int count = 0;
  for (uint64_t seed : o.seeds) {
    models += fmt::format("{} --seeds {} --only collect,wm,wm_dropout,clf,lang,calibrate,calibrate_paper\n", base, seed);
    ++count;
    for (const char* phases : {"samplecomplexity,evaluate", "routes", "safemass"}) {
      evaluation += fmt::format("{} --seeds {} --only {}\n", base, seed, phases);
      ++count;
    }
    for (const AblationCell& cell : o.profile.all_cells()) {
      evaluation += fmt::format("{} --seeds {} --only ablations --cells {}\n", base, seed, cell.key());
      ++count;
    }
    if (o.dagger) {  // needs only the models of stage 1
      evaluation += fmt::format("{} --seeds {} --only dagger\n", base, seed);
      ++count;
    }
  }
  const std::string report = fmt::format("{} report {}\n", shell_quoted(program), shell_quoted(out));
  ++count;
  const std::vector<std::pair<std::string, std::string>> stages = {
      {"stage1_models.txt", models}, {"stage2_evaluate.txt", evaluation}, {"stage3_report.txt", report}};
  EmittedJobs emitted;
  for (const auto& [name, text] : stages) {
    const std::string path = jobs_dir + "/" + name;
    write_text_file(path, text);
    emitted.files.push_back(path);
  }
  write_text_file(jobs_dir + "/README.md",
                  fmt::format("# Jobs of `slgp reproduce --out {} --seeds {} --profile {}`\n\n"
                              "Run the stages in order; the commands of one stage are independent.\n\n"
                              "GNU parallel:\n\n    parallel < stage1_models.txt && parallel < stage2_evaluate.txt && "
                              "sh stage3_report.txt\n\n"
                              "Slurm (one array task per line; wait for each stage):\n\n"
                              "    N=$(wc -l < stage1_models.txt)\n"
                              "    sbatch --wait --array=1-$N --wrap 'sed -n \"${{SLURM_ARRAY_TASK_ID}}p\" "
                              "stage1_models.txt | sh'\n"
                              "    # the same for stage2_evaluate.txt, then: sh stage3_report.txt\n\n"
                              "A job that is re-run skips what is already done (phase markers in "
                              "seed-S/phases/, ablation cells in seed-S/eval/ablations/).\n",
                              out, fmt::join(o.seeds, ","), o.profile.name));
  emitted.commands = count;
  return emitted;
}

}  // namespace slgp::app::reproduce
