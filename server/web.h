// segfilld serve --http: the lab's read-only web page (jobs, a job, compare,
// downloads) and its JSON (/api/...), an embedded cpp-httplib server over the
// same core, store queries and figure code as the gRPC service and the CLI
// (docs/architecture.md). Access as gRPC: the Authenticator decides; a token
// comes as "Authorization: Bearer" or from the login form's HttpOnly cookie.
#pragma once

#include <memory>
#include <string>

#include "server/auth.h"
#include "server/job_manager.h"
#include "server/status.h"
#include "server/store.h"

namespace segfill::server {

struct WebOptions {
  std::string listen;             // ADDR:PORT; port 0 picks a free one
  std::string tls_cert, tls_key;  // both set: HTTPS
};

class WebServer {
 public:
  WebServer(JobManager* core, Store* store, const Authenticator* auth);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // Binds and serves in a thread of its own; *port is the bound port.
  Status Start(const WebOptions& options, int* port);
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The page's static parts (web_assets.cc): the three HTML shells, script and
// style sheet.
std::string WebPage(const std::string& page, const std::string& title);
const std::string& WebScript();
const std::string& WebStyle();
std::string WebLoginPage(const std::string& message);

}  // namespace segfill::server
