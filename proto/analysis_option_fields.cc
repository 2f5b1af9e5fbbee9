#include "proto/analysis_option_fields.h"

#include <cstdint>
#include <string>
#include <variant>

namespace gallop {

const std::vector<AnalysisOptionField>& AnalysisOptionFields() {
  static const std::vector<AnalysisOptionField>* fields = [] {
    auto* out = new std::vector<AnalysisOptionField>;
    const google::protobuf::Descriptor* descriptor = v1::AnalysisOptions::descriptor();
    for (const OptionSpec& spec : OptionTable()) {
      if (const auto* field = descriptor->FindFieldByName(spec.key)) out->push_back({&spec, field});
    }
    return out;
  }();
  return *fields;
}

const AnalysisOptionField* FindAnalysisOptionField(std::string_view key) {
  for (const AnalysisOptionField& f : AnalysisOptionFields()) {
    if (f.spec->key == key) return &f;
  }
  return nullptr;
}

OptionValue GetAnalysisOptionField(const v1::AnalysisOptions& options,
                                   const google::protobuf::FieldDescriptor* field) {
  const google::protobuf::Reflection* r = options.GetReflection();
  switch (field->cpp_type()) {
    case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE:
      return r->GetDouble(options, field);
    case google::protobuf::FieldDescriptor::CPPTYPE_INT64:
      return r->GetInt64(options, field);
    case google::protobuf::FieldDescriptor::CPPTYPE_INT32:
      return int64_t{r->GetInt32(options, field)};
    case google::protobuf::FieldDescriptor::CPPTYPE_BOOL:
      return r->GetBool(options, field);
    default:
      return std::string(r->GetString(options, field));
  }
}

void SetAnalysisOptionField(const OptionValue& value,
                            const google::protobuf::FieldDescriptor* field,
                            v1::AnalysisOptions* out) {
  const google::protobuf::Reflection* r = out->GetReflection();
  const auto number = [&value]() -> double {
    if (const int64_t* i = std::get_if<int64_t>(&value)) return static_cast<double>(*i);
    if (const double* d = std::get_if<double>(&value)) return *d;
    return 0;
  };
  const auto integer = [&value]() -> int64_t {
    if (const int64_t* i = std::get_if<int64_t>(&value)) return *i;
    return 0;
  };
  switch (field->cpp_type()) {
    case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE:
      r->SetDouble(out, field, number());
      break;
    case google::protobuf::FieldDescriptor::CPPTYPE_INT64:
      r->SetInt64(out, field, integer());
      break;
    case google::protobuf::FieldDescriptor::CPPTYPE_INT32:
      r->SetInt32(out, field, static_cast<int32_t>(integer()));
      break;
    case google::protobuf::FieldDescriptor::CPPTYPE_BOOL:
      if (const bool* b = std::get_if<bool>(&value)) r->SetBool(out, field, *b);
      break;
    default:
      if (const std::string* t = std::get_if<std::string>(&value)) r->SetString(out, field, *t);
      break;
  }
}

}  // namespace gallop
