// report.md of `slgp calibrate`: the calibration report (engine) as Markdown —
// how τ was chosen, Table 1's selection bias, ε_wm, L_c, the bound of
// Theorem 5.5, trajectory-level rates and the selective-risk curve, each
// next to the paper's number (paper_numbers.h).
#pragma once

#include <string>

#include "slgp/engine/calibration/calibration.h"

namespace slgp::app {

std::string calibration_markdown(const calibration::CalibrationReport& report);

}  // namespace slgp::app
