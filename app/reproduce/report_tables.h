// The report's tables, one function each (report_tables.cpp): Table 1 for
// both objectives, Table 2, route accuracy, Table 3, Table 4, Table 6, the
// world-model quality of Appendix E, DAgger (when a seed ran it) and the
// pipeline's timing.
#pragma once

#include <vector>

#include "report_data.h"

namespace slgp::app::reproduce {

// Every table in report order; a table whose data no seed has (the paper
// objective's Table 1 in an older folder, DAgger without --dagger) is left out.
std::vector<Section> report_tables(const ReportContext& c);

// Wall and CPU time of each phase (report.json["timing"]); empty Markdown when no seed has a marker.
Section timing_section(const ReportContext& c);

}  // namespace slgp::app::reproduce
