// Loading a seed folder, statistics over seeds, formatting and row specs (report_data.h).
#include "report_data.h"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "json_files.h"
#include "pipeline.h"
#include "slgp/engine/error.h"

namespace slgp::app::reproduce {
namespace {

namespace fs = std::filesystem;

ordered_json load_if_exists(const std::string& path) {
  return fs::exists(path) ? read_json_file(path) : ordered_json(nullptr);
}

// Table 4 reads the `slgp samplecomplexity --json` layout of today; an older one is refused with the fix.
void check_samplecomplexity_layout(const SeedData& s) {
  if (!s.samplecomplexity.is_object()) return;
  const ordered_json& rows = s.samplecomplexity.value("rows", ordered_json::array());
  if (!rows.is_array() || (!rows.empty() && !rows[0].value("eq9_printed", ordered_json()).is_object())) {
    throw Error(fmt::format("{}/eval/samplecomplexity.json has an older layout: delete {}/phases/samplecomplexity.json "
                            "and run `slgp reproduce --out ... --only samplecomplexity` again (it takes a second)",
                            s.dir, s.dir));
  }
}

const ordered_json* method_entry(const ordered_json& evaluation, const std::string& method) {
  if (evaluation.is_null() || !evaluation.contains("methods")) return nullptr;
  for (const ordered_json& m : evaluation["methods"]) {
    if (m.value("method", "") == method) return &m;
  }
  return nullptr;
}

Stat stat_of(const std::vector<double>& all) {
  Stat s;
  for (double v : all) {
    if (std::isfinite(v)) s.values.push_back(v);
  }
  if (s.values.empty()) return s;
  double sum = 0;
  for (double v : s.values) sum += v;
  s.mean = sum / s.values.size();
  double sq = 0;
  for (double v : s.values) sq += (v - s.mean) * (v - s.mean);
  s.std = s.values.size() > 1 ? std::sqrt(sq / (s.values.size() - 1)) : 0.0;
  return s;
}

std::string row_note(const ReportContext& c, const RowSpec& spec, const Stat& ours) {
  if (!spec.fixed_note.empty()) return spec.fixed_note;
  if (!spec.target_met.empty() && spec.paper && !ours.empty() && ours.mean <= *spec.paper) {
    return (c.quick ? "quick profile; " : "") + spec.target_met;
  }
  return compare_note(ours, spec.paper, spec.tolerance, spec.reason, c.quick);
}

}  // namespace

SeedData load_seed(const std::string& dir) {
  SeedData s;
  s.dir = dir;
  s.profile = load_if_exists(dir + "/profile.json");
  s.wm = load_if_exists(dir + "/wm/metrics.json");
  s.wm_dropout = load_if_exists(dir + "/wm/metrics_dropout.json");
  s.clf = load_if_exists(dir + "/clf/metrics.json");
  s.lang = load_if_exists(dir + "/lang/metrics.json");
  s.calib = load_if_exists(dir + "/calib/report.json");
  s.calib_paper = load_if_exists(dir + "/calib/paper/report.json");
  s.table2 = load_if_exists(dir + "/eval/table2.json");
  s.routes = load_if_exists(dir + "/eval/routes.json");
  s.safemass = load_if_exists(dir + "/eval/safemass.json");
  s.samplecomplexity = load_if_exists(dir + "/eval/samplecomplexity.json");
  check_samplecomplexity_layout(s);
  s.dagger = load_if_exists(dir + "/dagger/report.json");
  s.dagger_calib = load_if_exists(dir + "/dagger/calib/report.json");
  for (const std::string& phase : phase_names()) {
    const ordered_json marker = load_if_exists(marker_path(dir, phase));
    if (marker.is_object()) s.markers[phase] = marker;
  }
  const fs::path cells = fs::path(dir) / "eval" / "ablations";
  if (fs::exists(cells)) {
    for (const auto& entry : fs::directory_iterator(cells)) {
      if (entry.path().extension() == ".json") s.cells[entry.path().stem().string()] = read_json_file(entry.path());
    }
  }
  return s;
}

double at(const ordered_json& j, const std::string& pointer) {
  if (j.is_null()) return kNaN;
  const ordered_json::json_pointer p(pointer);
  if (!j.contains(p)) return kNaN;
  const ordered_json& v = j.at(p);
  return v.is_number() ? v.get<double>() : kNaN;
}

double method_value(const ordered_json& evaluation, const std::string& method, const std::string& pointer) {
  const ordered_json* m = method_entry(evaluation, method);
  return m ? at(*m, pointer) : kNaN;
}

double cell_value(const SeedData& s, const AblationCell& cell, const std::string& pointer) {
  const auto it = s.cells.find(cell.key());
  return it == s.cells.end() ? kNaN : method_value(it->second, kAblationMethod, pointer);
}

Getter from(ordered_json SeedData::*file, std::string pointer) {
  return [file, pointer = std::move(pointer)](const SeedData& s) { return at(s.*file, pointer); };
}

Stat over_seeds(const std::vector<SeedData>& seeds, const Getter& get) {
  std::vector<double> v;
  for (const SeedData& s : seeds) v.push_back(get(s));
  return stat_of(v);
}

ordered_json to_json(const Stat& s) {
  if (s.empty()) return nullptr;
  return {{"mean", s.mean}, {"std", s.std}, {"n", s.values.size()}, {"values", s.values}};
}

ordered_json paper_json(std::optional<double> v) { return v ? ordered_json(*v) : ordered_json(nullptr); }

std::string format_value(double v, Unit unit, int decimals) {
  if (!std::isfinite(v)) return "—";
  switch (unit) {
    case Unit::kPercent: return fmt::format("{:.{}f}%", 100 * v, decimals);
    case Unit::kScientific: return fmt::format("{:.{}e}", v, decimals);
    case Unit::kCount: return fmt::format("{:.0f}", v);
    case Unit::kNumber: break;
  }
  return fmt::format("{:.{}f}", v, decimals);
}

std::string format_stat(const Stat& s, Unit unit, int decimals) {
  if (s.empty()) return "—";
  if (s.values.size() == 1) return format_value(s.mean, unit, decimals);
  return format_value(s.mean, unit, decimals) + " ± " + format_value(s.std, unit, decimals);
}

std::string format_paper(std::optional<double> v, Unit unit, int decimals) {
  return v ? format_value(*v, unit, decimals) : "—";
}

std::string cell_markdown(const Stat& ours, std::optional<double> paper, Unit unit, int decimals) {
  return format_stat(ours, unit, decimals) + " (" + format_paper(paper, unit, decimals) + ")";
}

std::string compare_note(const Stat& ours, std::optional<double> paper, double tolerance, const std::string& reason,
                         bool quick) {
  std::string note;
  if (ours.empty()) note = "not measured (the phase's output is missing)";
  else if (!paper) note = "not reported by the paper";
  else if (std::fabs(ours.mean - *paper) <= tolerance) note = "agrees";
  else note = "differs: " + reason;
  if (quick && !ours.empty()) note = "quick profile (tiny models, short episodes); " + note;
  return note;
}

std::vector<Row> evaluate_rows(const ReportContext& c, const std::vector<RowSpec>& specs) {
  std::vector<Row> rows;
  for (const RowSpec& spec : specs) {
    Row row{spec.label, c.over(spec.value), spec.paper, spec.unit, spec.decimals, ""};
    row.note = row_note(c, spec, row.ours);
    rows.push_back(std::move(row));
  }
  return rows;
}

ordered_json rows_json(const std::vector<Row>& rows) {
  ordered_json out = ordered_json::array();
  for (const Row& r : rows) {
    out.push_back({{"quantity", r.quantity}, {"ours", to_json(r.ours)}, {"paper", paper_json(r.paper)},
                   {"note", r.note}});
  }
  return out;
}

std::string rows_markdown(const std::vector<Row>& rows, size_t seeds) {
  std::string md = fmt::format("| quantity | ours ({} seed{}) | paper | where and why ours differs |\n|---|---|---|---|\n",
                               seeds, seeds == 1 ? "" : "s");
  for (const Row& r : rows) {
    md += fmt::format("| {} | {} | {} | {} |\n", r.quantity, format_stat(r.ours, r.unit, r.decimals),
                      format_paper(r.paper, r.unit, r.decimals), r.note);
  }
  return md;
}

}  // namespace slgp::app::reproduce
