// Messages as one line of JSON, and the shortest decimals: what the CLI's
// --json, the sweep rows and segfilld's web API (/api/...) print.
#pragma once

#include <google/protobuf/message.h>

#include <string>

#include "analysis/json_report.h"

namespace segfill::cli {

// One line of JSON for programs: the proto's field names, every scalar field
// (defaults too; an unset optional one as null), integers as numbers, enums
// as lowercase words without their prefix ("completed"), a Segregation in
// the layout of analysis::SegregationJson, unset messages left out.
std::string ToJson(const google::protobuf::Message& message);
// "completed" for JOB_STATE_COMPLETED, "fine" for ACCURACY_FINE
std::string EnumWord(const google::protobuf::EnumValueDescriptor* value);
// the shortest decimal that reads back as v (std::to_chars); "" for NaN
std::string CsvNumber(double v);

}  // namespace segfill::cli
