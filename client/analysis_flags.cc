#include "client/analysis_flags.h"

#include <CLI/CLI.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/method_options.h"

namespace gallop::client {
namespace {

// The type shown in --help.
std::string TypeName(const OptionSpec& spec) {
  switch (spec.type) {
    case OptionType::kInt:
      return "INT";
    case OptionType::kDouble:
      return "FLOAT";
    case OptionType::kEnum:
      return absl::StrJoin(spec.names, "|");
    case OptionType::kBool:
      break;
  }
  return "";
}

// Refuses, while the command line is parsed, a value that does not parse or is out of range.
CLI::Validator RangeValidator(const OptionSpec& spec) {
  return CLI::Validator(
      [&spec](std::string& input) -> std::string {
        MethodOptions scratch;
        if (const std::string expected = SetOptionFromText(spec, input, &scratch);
            !expected.empty()) {
          return absl::StrCat(spec.key, " = '", input, "': expected ", expected);
        }
        if (!OptionInRange(spec, spec.get(scratch))) {
          return absl::StrCat(spec.key, " = ", input, ", expected ", OptionExpectation(spec));
        }
        return "";
      },
      OptionRangeText(spec));
}

}  // namespace

void AnalysisFlagSet::ApplyGiven(AnalysisOptions* target) const {
  MethodOptions method;
  method.analysis = *target;
  for (const Binding& b : bindings_) {
    if (b.option->count() == 0) continue;
    // The validator accepted the text: setting it cannot fail.
    if (b.on != nullptr) {
      b.spec->set(*b.on, &method);
    } else {
      SetOptionFromText(*b.spec, *b.text, &method);
    }
  }
  *target = method.analysis;
}

bool AnalysisFlagSet::AnyGiven() const {
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0) return true;
  }
  return false;
}

std::vector<std::pair<const OptionSpec*, OptionValue>> AnalysisFlagSet::Given() const {
  AnalysisOptions given;
  ApplyGiven(&given);
  MethodOptions method;
  method.analysis = given;
  std::vector<std::pair<const OptionSpec*, OptionValue>> out;
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0) out.emplace_back(b.spec, b.spec->get(method));
  }
  return out;
}

AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, const AnalysisOptions& defaults) {
  return AddAnalysisFlags(cmd, defaults, [](const OptionSpec&) { return true; });
}

AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, const std::optional<AnalysisOptions>& defaults,
                                 const std::function<bool(const OptionSpec&)>& include) {
  MethodOptions shown;
  if (defaults) shown.analysis = *defaults;
  AnalysisFlagSet set;
  for (const OptionSpec& spec : OptionTable()) {
    if (spec.flag.empty() || !include(spec)) continue;
    AnalysisFlagSet::Binding b{&spec, nullptr, nullptr, nullptr};
    if (spec.type == OptionType::kBool) {
      b.on = std::make_shared<bool>(std::get<bool>(spec.get(shown)));
      b.option =
          cmd->add_flag(absl::StrCat("--", spec.flag, ",!--no-", spec.flag), *b.on, spec.help);
    } else {
      b.text = std::make_shared<std::string>(FormatOptionValue(spec.get(shown)));
      b.option = cmd->add_option(absl::StrCat("--", spec.flag), *b.text, spec.help)
                     ->check(RangeValidator(spec))
                     ->type_name(TypeName(spec));
      if (defaults) b.option->default_str(*b.text);
    }
    set.bindings_.push_back(std::move(b));
  }
  return set;
}

}  // namespace gallop::client
