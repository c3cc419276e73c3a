// `slgp reproduce --emit-jobs`: the pipeline as independent shell commands
// for an existing scheduler (GNU parallel, a Slurm job array). Three stages,
// one file each under DIR/jobs/: the models of each seed (collect → train →
// calibrate), then one command per (seed, evaluation phase or ablation cell),
// then `slgp report DIR`. Commands within a stage are independent; a stage
// needs the previous one finished.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline.h"

namespace slgp::app::reproduce {

struct EmittedJobs {
  std::vector<std::string> files;  // the stage files, in order
  int commands = 0;
};

// `program` is the slgp executable to call (its absolute path when known).
EmittedJobs emit_jobs(const PipelineOptions& options, const std::string& program);

}  // namespace slgp::app::reproduce
