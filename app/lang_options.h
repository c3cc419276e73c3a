// Where a command finds the language aligner: `--lang DIR` (DIR/aligner.ckpt),
// else RUN/lang/aligner.ckpt when `--run RUN` has one, else the map's bundled
// aligner (assets/models/lang/aligner.ckpt for ColorDoor,
// assets/models/maps/NAME/lang/aligner.ckpt for another bundled map), else
// one trained on the map's first use and cached per user ($SLGP_CACHE, or
// ~/.cache/slgp/aligners/NAME-HASH/), so a map typed a minute ago takes
// instructions in its colours with no step the user runs. Also the text form of a match printed by
// `slgp match`.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "slgp/engine/language/aligner.h"

namespace slgp::app {

struct LanguageOptions {
  std::string lang;  // explicit folder with aligner.ckpt

  void add_to(CLI::App* command);
  // The aligner file for a run folder (may be empty) on `maze`; throws
  // slgp::Error when an explicit --lang folder has no aligner or nothing is
  // found at all.
  std::string aligner_path(const std::string& run, const maze::Maze& maze) const;
};

// The training of an aligner on a map's first use: seconds, not train-lang's minute.
language::AlignerTrainConfig first_use_training();

// The human-readable report of `slgp match`.
std::string format_match(const language::Match& match, bool explain, const language::Aligner& aligner);

}  // namespace slgp::app
