// The one table of the method's options (analysis, cluster model, score): key, command-line flag,
// member, type, range or names, help. Everything that enumerates options loops over it: the
// `--method-option` keys and DescribeMethod (core/method.h), the analysis flags
// (client/analysis_flags.h), the range checks (ValidateAnalysisOptions, MotionModel::Train and
// Deserialize, ValidateMethodScore), the JSON report and the proto conversion of the server.
// Adding an option is one entry in option_table.cc.
#ifndef GALLOP_CORE_OPTION_TABLE_H_
#define GALLOP_CORE_OPTION_TABLE_H_

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/method_options.h"

namespace gallop {

// Which struct an option belongs to, and so which check covers it.
enum class OptionGroup {
  kAnalysis,    // AnalysisOptions outside `histograms` (ValidateAnalysisOptions)
  kHistograms,  // AnalysisOptions::histograms: checked only with compute_histograms
  kModel,       // MotionModelOptions (MotionModel::Train and Deserialize)
  kScore,       // MethodOptions::histogram_weight (ValidateMethodScore)
};

enum class OptionType { kBool, kInt, kDouble, kEnum };

// The values a number may take: [min, max], an end excluded when open, an infinite end
// unbounded. A kDouble must also be finite.
struct OptionRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;
};

// An option's value: bool for kBool, int64_t for kInt, double for kDouble, the name for kEnum.
using OptionValue = std::variant<bool, int64_t, double, std::string>;

struct OptionSpec {
  // The --method-option key, the key of the JSON reports and, where gallop.v1.AnalysisOptions
  // has one, the proto field's name.
  std::string key;
  // The analysis flag without "--" ("" = none); a kBool flag has its --no- form too.
  std::string flag;
  // The member within MethodOptions, for messages where it differs from the key.
  std::string field;
  OptionGroup group = OptionGroup::kAnalysis;
  OptionType type = OptionType::kDouble;
  // kInt and kDouble only.
  OptionRange range;
  // kEnum only: the names accepted (ASCII case ignored), in the order help lists them.
  std::vector<std::string> names;
  // One line with the unit, for --help.
  std::string help;
  // A method option: a --method-option key and part of DescribeMethod. False for properties of
  // the input (frame_rate) and internal settings.
  bool method_key = true;
  // When the printed value equals this, DescribeMethod leaves the option out: keys added after
  // servers stored their description must not change the stored text of the methods that do
  // not use them (a changed text makes a server redo every stored analysis).
  std::optional<std::string> described_unless;
  std::function<OptionValue(const MethodOptions&)> get;
  // Sets the option from a value of its type; returns what was expected ("" when set) for an
  // unknown name or an integer the member cannot hold. Does not check the range.
  std::function<std::string(const OptionValue&, MethodOptions*)> set;
};

// Every option, in a stable order (that of DescribeMethod).
const std::vector<OptionSpec>& OptionTable();

// The entry of `key`, or null.
const OptionSpec* FindOption(std::string_view key);

// `value` as DescribeMethod prints it: true/false, the integer, absl::StrCat of the double, the
// name.
std::string FormatOptionValue(const OptionValue& value);

// Parses `text` as a value of `spec` and sets it (no range check). Returns what was expected
// ("" when set): "true or false", "a finite number", "an integer", the names.
std::string SetOptionFromText(const OptionSpec& spec, std::string_view text, MethodOptions* method);

// The range of a number as text: "in [0, 1]", "in (0, 1]", ">= 0", "> 0"; "" when unbounded
// or not a number.
std::string OptionRangeText(const OptionSpec& spec);

// What the range admits, e.g. "a finite number in [0, 1]", "an integer >= 1"; the names for a
// kEnum, "true or false" for a kBool.
std::string OptionExpectation(const OptionSpec& spec);

// Whether `value` is within the range of `spec` (always for kBool and kEnum).
bool OptionInRange(const OptionSpec& spec, const OptionValue& value);

// "" when every option of `group` in `method` is within its range, else the first one outside,
// as "<member> = <value>, expected <OptionExpectation> (option <key>)": the member's name (after
// "histogram " for kHistograms), and the key where it differs.
std::string OptionGroupError(const MethodOptions& method, OptionGroup group);

}  // namespace gallop

#endif  // GALLOP_CORE_OPTION_TABLE_H_
