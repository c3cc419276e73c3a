// The phases of `slgp reproduce` for one seed, in order: collect → train the
// world model (and its MC-dropout variant for RCE) → train the classifier →
// train the aligner → calibrate τ → sample complexity → evaluate (Table 2) →
// route episodes (route accuracy, Figure 4, the maze figures) → safe mass
// (Figure 3) → ablations (Tables 3 and 6, Figure 7) → with --dagger, DAgger
// refinement of the classifier and a calibration of τ for it (seed-S/dagger/). Each phase writes its
// outputs into DIR/seed-S/ (the run-folder layout of SPEC §8) and, last, a
// marker DIR/seed-S/phases/PHASE.json, so a re-run skips finished phases and
// an interrupted run loses only the phase in progress (training phases even
// resume inside the phase from their training state; ablation cells are
// saved one by one). The report and the figures are report.h and figures.h.
#pragma once

#include <cstdint>
#include <string>

#include "slgp/engine/maze.h"
#include <vector>

#include "profile.h"
#include "seed_folder.h"

namespace slgp::app::reproduce {

struct PipelineOptions {
  std::string out;                  // DIR
  std::vector<uint64_t> seeds;
  Profile profile;
  std::vector<std::string> phases;  // empty: every phase
  std::vector<std::string> cells;   // ablation cell keys (empty: every cell of the profile)
  int threads = 0;                  // 0: all cores
  bool dagger = false;              // add the dagger phase (refine the classifier, recalibrate τ)
  std::string map;                  // --map FILE: the maze of every phase ("" = the bundled ColorDoor)
};

// Phase names in pipeline order.
const std::vector<std::string>& phase_names();
// Throws slgp::Error naming the known phases when `name` is not one.
void check_phase_name(const std::string& name);

struct SeedRunSummary {
  int phases_run = 0, phases_skipped = 0;
  double seconds = 0;
};

// Runs the selected phases of one seed; a finished phase (its marker exists)
// is skipped with a message. `seed_index` / `seed_count` are for the progress line.
SeedRunSummary run_seed(const PipelineOptions& options, uint64_t seed, int seed_index, int seed_count);

}  // namespace slgp::app::reproduce
