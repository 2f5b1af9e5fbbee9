// Values for the tests that walk the option table (core/option_table.h): one in range but not
// the default, and one just outside the range.
#ifndef GALLOP_TESTS_OPTION_VALUES_H_
#define GALLOP_TESTS_OPTION_VALUES_H_

#include <cmath>
#include <optional>

#include "core/option_table.h"

namespace gallop::testing {

// A value of `spec` within its range that differs from `current`, with a short exact text form
// (FormatOptionValue prints 6 significant digits).
inline OptionValue NonDefaultValue(const OptionSpec& spec, const OptionValue& current) {
  switch (spec.type) {
    case OptionType::kBool:
      return !std::get<bool>(current);
    case OptionType::kEnum:
      for (const std::string& name : spec.names) {
        if (OptionValue(name) != current) return name;
      }
      break;
    case OptionType::kInt: {
      const int64_t i = std::get<int64_t>(current);
      for (const int64_t v : {i + 1, i - 1}) {
        if (OptionInRange(spec, v)) return v;
      }
      break;
    }
    case OptionType::kDouble: {
      const OptionRange& r = spec.range;
      const double mid = std::isfinite(r.min) && std::isfinite(r.max) ? (r.min + r.max) / 2 : 0.5;
      for (const double v : {mid, 0.25, 0.75, 1.5, 2.5}) {
        if (OptionInRange(spec, v) && OptionValue(v) != current) return v;
      }
      break;
    }
  }
  return current;
}

// A number just outside the range of `spec` (an open end itself, else one past a closed end);
// nullopt when unbounded, a kBool or a kEnum.
inline std::optional<OptionValue> OutOfRangeValue(const OptionSpec& spec) {
  if (spec.type != OptionType::kInt && spec.type != OptionType::kDouble) return std::nullopt;
  const OptionRange& r = spec.range;
  double v = 0;
  if (std::isfinite(r.min)) {
    v = r.min_open ? r.min : r.min - 1;
  } else if (std::isfinite(r.max)) {
    v = r.max_open ? r.max : r.max + 1;
  } else {
    return std::nullopt;
  }
  if (spec.type == OptionType::kInt) return static_cast<int64_t>(v);
  return v;
}

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_OPTION_VALUES_H_
