// Settings of `segfilld serve`: flags, or the same names in a config file
// ("key = value" lines, '#' comments; see deploy/segfilld.conf). Flags win.
#pragma once

#include <string>

#include "server/job_manager.h"
#include "server/slurm.h"
#include "server/status.h"

namespace segfill::server {

struct ServeConfig {
  std::string db;  // default: DATA_DIR/segfill.db
  std::string data_dir = ".segfill";
  std::string listen = "127.0.0.1:50051";
  std::string tls_cert;  // PEM; required off loopback
  std::string tls_key;
  std::string tokens;     // tokens file; required off loopback
  std::string port_file;  // written with the bound port once serving
  std::string http;       // ADDR:PORT of the web page (server/web.h); empty = none
  CoreOptions core;
  // local: a child process per job; thread: the engine in the worker
  // thread (no isolation: for debugging); slurm: a Slurm job per job
  std::string executor = "local";
  std::string job_runner;                // segfilld binary of the local children; "" = this one
  SlurmOptions slurm;                    // --slurm-*; shared_dir default DATA_DIR/slurm
  ServeConfig() { core.calibrate = 1; }  // --calibrate
};

// Parses argv (after "serve") with the shared option parser (client/offline/
// cli.h); a --config FILE is read first, then the flags.
Status ParseServeArgs(int argc, char** argv, ServeConfig* config);

// The --help text of serve.
std::string ServeUsage();

}  // namespace segfill::server
