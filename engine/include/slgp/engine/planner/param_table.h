// Named, range-checked access to a parameter struct: each entry points at a
// field of the struct and carries its range and a one-line help. The CLI's
// `--set key=value`, the explorer's `set key value` and every report use it;
// the planner's hot loop reads the struct's fields directly.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace slgp::planner {

enum class EliteMode { kSoft, kHard, kHybrid };
const char* elite_mode_name(EliteMode mode);
// The networks' arithmetic while planning: FP32, or bf16 weights and inputs
// of the hidden layers with FP32 accumulation (nn/dense_kernels_bf16.h).
enum class Precision { kFp32, kBf16 };
const char* precision_name(Precision precision);

struct ParamEntry {
  std::string name;
  std::variant<float*, int*, bool*, EliteMode*, Precision*> field;
  double min = 0, max = 0;  // inclusive range of numeric fields
  std::string help;
};

class ParamTable {
 public:
  void add(std::string name, float* field, double min, double max, std::string help);
  void add(std::string name, int* field, int min, int max, std::string help);
  void add(std::string name, bool* field, std::string help);
  void add(std::string name, EliteMode* field, std::string help);
  void add(std::string name, Precision* field, std::string help);

  const std::vector<ParamEntry>& entries() const { return entries_; }
  const ParamEntry* find(const std::string& name) const;
  // Parses and range-checks `value`; throws slgp::Error naming the parameter,
  // its range and the known names when `name` is unknown.
  void set(const std::string& name, const std::string& value);
  // "name=value" as given to --set.
  void set_assignment(const std::string& assignment);
  std::string get(const std::string& name) const;
  std::vector<std::string> names() const;
  nlohmann::json to_json() const;
  // One line per parameter: name, value, range, help.
  std::string describe() const;

 private:
  std::vector<ParamEntry> entries_;
};

}  // namespace slgp::planner
