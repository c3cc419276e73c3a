// The report's building blocks, shared by report.cpp (loading and assembly)
// and report_tables.cpp (one function per table): a seed folder's outputs,
// statistics over seeds, value formatting, the "agrees / differs: why" note,
// and the row spec of a "quantity | ours | paper | note" table — label, where
// the value is, the paper's number, unit, the tolerance that decides
// "agrees", and the reason text when it does not.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "profile.h"

namespace slgp::app::reproduce {

using ordered_json = nlohmann::ordered_json;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Everything one seed folder holds; a missing file is a null json.
struct SeedData {
  std::string dir;
  ordered_json profile, wm, wm_dropout, clf, lang, calib, table2, routes, safemass, samplecomplexity;
  ordered_json calib_paper;           // the paper's objective calibrated (calib/paper/), beside ours
  ordered_json dagger, dagger_calib;  // --dagger only
  std::map<std::string, ordered_json> cells;
  std::map<std::string, ordered_json> markers;  // phases/PHASE.json: wall and CPU seconds of each finished phase
};

SeedData load_seed(const std::string& dir);

// The number at a JSON pointer, NaN when absent or not a number.
double at(const ordered_json& j, const std::string& pointer);
// The number at `pointer` in the entry of `method` of an evaluation file ({"methods": [...]}).
double method_value(const ordered_json& evaluation, const std::string& method, const std::string& pointer);
// The number at `pointer` in an ablation cell's result, NaN when the seed lacks the cell.
double cell_value(const SeedData& s, const AblationCell& cell, const std::string& pointer);

// A seed's number; NaN when the seed does not have it.
using Getter = std::function<double(const SeedData&)>;
// The number at `pointer` of one of a seed's files.
Getter from(ordered_json SeedData::*file, std::string pointer);

struct Stat {
  std::vector<double> values;
  double mean = kNaN, std = kNaN;
  bool empty() const { return values.empty(); }
};

// Mean ± std (n − 1) of the finite values a getter gives over the seeds.
Stat over_seeds(const std::vector<SeedData>& seeds, const Getter& get);
ordered_json to_json(const Stat& s);
ordered_json paper_json(std::optional<double> v);

// How a quantity is shown.
enum class Unit { kPercent, kNumber, kScientific, kCount };

std::string format_value(double v, Unit unit, int decimals);
std::string format_stat(const Stat& s, Unit unit, int decimals);
std::string format_paper(std::optional<double> v, Unit unit, int decimals);
// "ours (paper)".
std::string cell_markdown(const Stat& ours, std::optional<double> paper, Unit unit, int decimals);

// "agrees" when the mean is within `tolerance` (absolute) of the paper's
// number, otherwise "differs: " and the reason the project knows.
std::string compare_note(const Stat& ours, std::optional<double> paper, double tolerance, const std::string& reason,
                         bool quick);

// What one report is made from.
struct ReportContext {
  const std::vector<SeedData>& seeds;
  const Profile& profile;
  bool quick = false;
  Stat over(const Getter& get) const { return over_seeds(seeds, get); }
};

// One row of a "quantity | ours | paper | note" table, as data:
//   RowSpec("one-step RMSE", from(&SeedData::wm, "/…/one_step_rmse"), paper::kOneStepRmse, Unit::kScientific, 2)
//       .within(0.02, "why ours differs")
struct RowSpec {
  RowSpec(std::string label_, Getter value_, std::optional<double> paper_, Unit unit_, int decimals_)
      : label(std::move(label_)), value(std::move(value_)), paper(paper_), unit(unit_), decimals(decimals_) {}

  std::string label;
  Getter value;
  std::optional<double> paper;
  Unit unit = Unit::kNumber;
  int decimals = 3;
  double tolerance = 0;    // |ours − paper| ≤ tolerance: "agrees"
  std::string reason;      // why ours differs, when it does
  std::string target_met;  // when set: the note if ours ≤ paper (the paper's number is a target)
  std::string fixed_note;  // when set: the note, whatever the numbers

  RowSpec within(double t, std::string why) && {
    tolerance = t;
    reason = std::move(why);
    return std::move(*this);
  }
  RowSpec or_meets_target(std::string note) && {
    target_met = std::move(note);
    return std::move(*this);
  }
  RowSpec noted(std::string note) && {
    fixed_note = std::move(note);
    return std::move(*this);
  }
};

// A row with its value over the seeds and its note.
struct Row {
  std::string quantity;
  Stat ours;
  std::optional<double> paper;
  Unit unit = Unit::kNumber;
  int decimals = 3;
  std::string note;
};

std::vector<Row> evaluate_rows(const ReportContext& c, const std::vector<RowSpec>& specs);
ordered_json rows_json(const std::vector<Row>& rows);
std::string rows_markdown(const std::vector<Row>& rows, size_t seeds);

// One part of the report: its key in report.json["tables"], its data, its Markdown.
struct Section {
  std::string key;
  ordered_json data;
  std::string markdown;
};

}  // namespace slgp::app::reproduce
