// Migrations of the result database: entry k takes user_version k to k + 1.
#pragma once

#include <string>
#include <vector>

namespace segfill::server {

const std::vector<std::string>& Migrations();

}  // namespace segfill::server
