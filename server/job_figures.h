// The paper's figures of one completed job (Figs. 3-8 as `segfill report`
// draws them, from the same code), kept with its files as figures/*.svg
// and figures/index.html.
#pragma once

#include <filesystem>
#include <string>

#include "segfill/v1/result.pb.h"
#include "server/status.h"

namespace segfill::server {

Status WriteJobFigures(const std::filesystem::path& dir, const std::string& label,
                       const v1::Segregation& segregation);

}  // namespace segfill::server
