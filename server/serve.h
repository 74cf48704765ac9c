// `segfilld serve` and `segfilld backup`.
#pragma once

namespace segfill::server {

// argv after the subcommand; returns the process exit code.
int ServeMain(int argc, char** argv);
int BackupMain(int argc, char** argv);

}  // namespace segfill::server
