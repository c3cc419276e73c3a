// DAgger-style data aggregation: a dataset extended with the transitions a
// planner executed (calibration::PlannerSteps), so a classifier retrained on
// it sees the states the planner visits, not only random-policy ones. The
// result keeps the dataset layout (train transitions first, then
// validation): [base train | planner train | base validation | planner
// validation]; planner episodes get indices after the base's.
#pragma once

#include <cstdint>
#include <functional>

#include "slgp/data/dataset.h"
#include "slgp/engine/calibration/planner_data.h"

namespace slgp::data {

// `to_validation(e)` says whether planner episode e goes to the validation
// part. Throws slgp::Error when the steps lack the executed actions.
Dataset aggregate_planner_steps(const Dataset& base, const calibration::PlannerSteps& steps,
                                const std::function<bool(uint32_t episode)>& to_validation);

}  // namespace slgp::data
