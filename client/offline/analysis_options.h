// The binning options that `segfill analyze` and `segfill report` share.
#pragma once

#include <string>
#include <vector>

#include "analysis/segregation.h"
#include "offline/cli.h"

namespace segfill::cli {

// --x-range, --z-bottom, --classes-mm, --x-sections, --z-sections,
// --ranges, --normalization.
std::vector<OptionSpec> AnalysisOptions();

// Settings from those options over the paper's defaults; false with *error
// naming the option when a value does not parse or the settings do not
// pass CheckSettings. --x-range is required.
bool SettingsFromArgs(const ParsedArgs& args, analysis::Settings* settings, std::string* error);

}  // namespace segfill::cli
