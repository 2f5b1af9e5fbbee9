// The option table's view of gallop.v1.AnalysisOptions: the entries of the table
// (core/option_table.h) whose key is the name of a field of the message, with that field, and
// the reads and writes of such a field as an OptionValue. The server's conversions
// (server/proto_convert.h) and the remote client's flags, JSON and text (client/remote/) loop
// over this list, so an option added to the table and to the message reaches every one of them.
#ifndef GALLOP_PROTO_ANALYSIS_OPTION_FIELDS_H_
#define GALLOP_PROTO_ANALYSIS_OPTION_FIELDS_H_

#include <string_view>
#include <vector>

#include "core/option_table.h"
#include "gallop/v1/gallop.pb.h"

namespace gallop {

struct AnalysisOptionField {
  const OptionSpec* spec;
  const google::protobuf::FieldDescriptor* field;
};

// Every such entry, in the order of OptionTable().
const std::vector<AnalysisOptionField>& AnalysisOptionFields();

// The entry whose key is `key`, or null when the message has no field of that name.
const AnalysisOptionField* FindAnalysisOptionField(std::string_view key);

// The value of `field` in `options` (its default when unset): a double, an int64_t (for the
// int64 and int32 fields), a bool or the string.
OptionValue GetAnalysisOptionField(const v1::AnalysisOptions& options,
                                   const google::protobuf::FieldDescriptor* field);

// Sets `field` of `out` to `value` converted to the field's type (an int64_t of an int32 field
// is truncated: callers pass values the table's range admits).
void SetAnalysisOptionField(const OptionValue& value,
                            const google::protobuf::FieldDescriptor* field,
                            v1::AnalysisOptions* out);

}  // namespace gallop

#endif  // GALLOP_PROTO_ANALYSIS_OPTION_FIELDS_H_
