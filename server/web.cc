#include "server/web.h"

#include <httplib.h>  // CPPHTTPLIB_OPENSSL_SUPPORT from its pkg-config Cflags

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "analysis/json_report.h"
#include "offline/report_figures.h"
#include "server/log.h"
#include "service/group_stats.h"
#include "service/proto_json.h"

namespace segfill::server {
namespace {

using analysis::JsonNumber;
using analysis::JsonString;

constexpr const char* kCookie = "segfill_token";
constexpr size_t kChunk = 1 << 20;

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) {
    if (!part.empty()) out.push_back(part);
  }
  return out;
}

int64_t ToInt(const std::string& s, int64_t fallback) {
  try {
    size_t used = 0;
    const int64_t v = std::stoll(s, &used);
    return used == s.size() ? v : fallback;
  } catch (...) {
    return fallback;
  }
}

std::string Param(const httplib::Request& req, const std::string& key) {
  return req.has_param(key) ? req.get_param_value(key) : std::string();
}

// Every value of a query parameter from the raw target: all after the first
// '=', so that "label=study=web" keeps its '=' unencoded too.
std::vector<std::string> RawParams(const httplib::Request& req, const std::string& key) {
  std::vector<std::string> out;
  const size_t q = req.target.find('?');
  if (q == std::string::npos) return out;
  for (const auto& part : Split(req.target.substr(q + 1), '&')) {
    const size_t eq = part.find('=');
    if (eq == std::string::npos) continue;
    if (httplib::detail::decode_url(part.substr(0, eq), true) == key) {
      out.push_back(httplib::detail::decode_url(part.substr(eq + 1), true));
    }
  }
  return out;
}

int HttpStatus(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk:
      return 200;
    case ErrorCode::kInvalidArgument:
      return 400;
    case ErrorCode::kNotFound:
      return 404;
    case ErrorCode::kFailedPrecondition:
      return 409;
    case ErrorCode::kUnauthenticated:
      return 401;
    case ErrorCode::kPermissionDenied:
      return 403;
    case ErrorCode::kResourceExhausted:
      return 429;
    case ErrorCode::kUnavailable:
      return 503;
    case ErrorCode::kInternal:
      return 500;
  }
  return 500;
}

void SendJson(httplib::Response& res, const std::string& json) {
  res.set_header("Cache-Control", "no-store");
  res.set_content(json, "application/json");
}

void SendError(httplib::Response& res, const Status& s) {
  res.status = HttpStatus(s.code());
  SendJson(res, "{\"error\":" + JsonString(s.message()) + "}");
}

std::string Labels(const std::map<std::string, std::string>& labels) {
  std::string out = "{";
  for (const auto& [k, v] : labels) {
    out += out.size() > 1 ? "," : "";
    out += JsonString(k) + ":" + JsonString(v);
  }
  return out + "}";
}

template <typename Map>
std::map<std::string, std::string> ToMap(const Map& m) {
  return {m.begin(), m.end()};
}

std::string Seconds(double s) { return s < 0 ? "null" : JsonNumber(s); }

// "key=value" or "key"
std::pair<std::string, std::string> LabelFilter(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos) return {text, ""};
  return {text.substr(0, eq), text.substr(eq + 1)};
}

// The token of a request: the bearer header, else the login cookie.
std::optional<std::string> Authorization(const httplib::Request& req) {
  if (req.has_header("Authorization")) return req.get_header_value("Authorization");
  const std::string cookies = req.get_header_value("Cookie");
  for (std::string part : Split(cookies, ';')) {
    part.erase(0, part.find_first_not_of(' '));
    const std::string prefix = std::string(kCookie) + "=";
    if (part.starts_with(prefix)) return "Bearer " + part.substr(prefix.size());
  }
  return std::nullopt;
}

// The figures of one job's analysis, as segfill report draws them.
std::string FiguresJson(const v1::Job& job, const v1::Result& result) {
  std::vector<cli::Material> materials(1);
  materials[0].label = "job " + std::to_string(job.id()) + " " + job.name();
  materials[0].source = "job " + std::to_string(job.id());
  materials[0].seg = result.segregation();
  const int nc = result.segregation().classes_size();
  std::string out = "[";
  for (const auto& f :
       cli::ReportFigures(materials, cli::DefaultProfileClasses(nc), cli::DefaultRatioPairs(nc))) {
    out += out.size() > 1 ? "," : "";
    out += std::string("{\"file\":") + JsonString(f.file) + ",\"title\":" + JsonString(f.title) +
           ",\"svg\":" + JsonString(f.svg) + "}";
  }
  return out + "]";
}

}  // namespace

struct WebServer::Impl {
  JobManager* core;
  Store* store;
  const Authenticator* auth;
  std::unique_ptr<httplib::Server> http;
  std::thread thread;
  bool tls = false;

  // The caller, or false after answering 401 (API) or a redirect to the
  // login form (pages).
  bool Authorize(const httplib::Request& req, httplib::Response& res, bool page) {
    Caller caller;
    std::optional<std::string> hint;
    if (req.has_header("x-segfill-user")) hint = req.get_header_value("x-segfill-user");
    const Status s = auth->Authenticate(Authorization(req), hint, &caller);
    if (s.ok()) return true;
    if (page) {
      res.set_redirect("/login");
    } else {
      SendError(res, s);
    }
    return false;
  }

  void Jobs(const httplib::Request& req, httplib::Response& res) {
    WebJobQuery q;
    q.states = Split(Param(req, "state"), ',');
    q.owner = Param(req, "owner");
    q.material = Param(req, "material");
    for (const auto& label : RawParams(req, "label")) {
      const auto [key, value] = LabelFilter(label);
      if (!key.empty()) q.labels[key] = value;
    }
    if (req.has_param("sort")) q.sort = Param(req, "sort");
    q.descending = Param(req, "order") != "asc";
    q.page = static_cast<int>(ToInt(Param(req, "page"), 0));
    q.page_size = static_cast<int>(ToInt(Param(req, "page_size"), 50));
    std::vector<WebJobRow> rows;
    int64_t total = 0;
    if (Status s = store->BrowseJobs(q, &rows, &total); !s.ok()) return SendError(res, s);
    std::string out =
        "{\"total\":" + std::to_string(total) + ",\"page\":" + std::to_string(std::max(q.page, 0)) +
        ",\"page_size\":" + std::to_string(std::clamp(q.page_size, 1, 1000)) + ",\"jobs\":[";
    for (size_t k = 0; k < rows.size(); ++k) {
      const WebJobRow& r = rows[k];
      double fraction = r.fraction;
      std::string phase = r.state == "running" ? "running" : r.state;
      if (r.state == "running") {  // live progress, from the core
        v1::Job job;
        if (core->GetJob(r.id, &job).ok()) {
          fraction = job.progress().fraction();
          phase = job.progress().phase();
        }
      }
      out += k ? "," : "";
      out += std::string("{\"id\":") + std::to_string(r.id) + ",\"name\":" + JsonString(r.name) +
             ",\"state\":" + JsonString(r.state) + ",\"phase\":" + JsonString(phase) +
             ",\"fraction\":" + JsonNumber(fraction) + ",\"material\":" + JsonString(r.material) +
             ",\"particles\":" + (r.particles < 0 ? "null" : std::to_string(r.particles)) +
             ",\"accuracy\":" + JsonString(r.accuracy) + ",\"owner\":" + JsonString(r.owner) +
             ",\"labels\":" + Labels(r.labels) +
             ",\"estimate_wall_seconds\":" + Seconds(r.estimate_wall_s) +
             ",\"actual_wall_seconds\":" + Seconds(r.actual_wall_s) +
             ",\"submitted_at\":" + JsonString(r.submitted_at) +
             ",\"result_job_id\":" + std::to_string(r.result_job_id) + "}";
    }
    SendJson(res, out + "]}");
  }

  void Facets(httplib::Response& res) {
    WebFacets f;
    if (Status s = store->BrowseFacets(&f); !s.ok()) return SendError(res, s);
    const auto list = [](const std::vector<std::string>& v) {
      std::string out = "[";
      for (const auto& s : v) {
        out += out.size() > 1 ? "," : "";
        out += JsonString(s);
      }
      return out + "]";
    };
    SendJson(res,
             "{\"states\":[\"queued\",\"running\",\"completed\",\"failed\",\"cancelled\"]"
             ",\"owners\":" +
                 list(f.owners) + ",\"materials\":" + list(f.materials) +
                 ",\"label_keys\":" + list(f.label_keys) + "}");
  }

  void Job(int64_t id, httplib::Response& res) {
    v1::Job job;
    if (Status s = core->GetJob(id, &job); !s.ok()) return SendError(res, s);
    std::string scene;
    if (Status s = store->GetSceneJson(id, &scene); !s.ok()) return SendError(res, s);
    v1::JobEstimate estimate;
    bool has_estimate = false;
    store->GetEstimate(RunJobId(job), &estimate, &has_estimate);
    std::string out = "{\"job\":" + cli::ToJson(job) + ",\"scene\":" + scene +
                      ",\"estimate\":" + (has_estimate ? cli::ToJson(estimate) : "null");
    v1::Result result;
    const bool done = job.state() == v1::JOB_STATE_COMPLETED && core->GetResult(id, &result).ok();
    out += ",\"result\":" + (done ? cli::ToJson(result) : std::string("null"));
    v1::ListArtifactsResponse artifacts;
    core->ListArtifacts(id, &artifacts);
    out += ",\"artifacts\":[";
    for (int k = 0; k < artifacts.artifacts_size(); ++k) {
      out += k ? "," : "";
      out += cli::ToJson(artifacts.artifacts(k));
    }
    out += "],\"figures\":" + (done ? FiguresJson(job, result) : std::string("[]"));
    SendJson(res, out + "}");
  }

  void Compare(const httplib::Request& req, httplib::Response& res) {
    std::vector<int64_t> ids;
    for (const auto& s : Split(Param(req, "jobs"), ',')) {
      const int64_t id = ToInt(s, 0);
      if (id > 0 && std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
    }
    if (const auto labels = RawParams(req, "label"); !labels.empty()) {
      WebJobQuery q;
      for (const auto& label : labels) {
        const auto [key, value] = LabelFilter(label);
        if (!key.empty()) q.labels[key] = value;
      }
      q.states = {"completed"};
      q.sort = "id";
      q.descending = false;
      q.page_size = 1000;
      std::vector<WebJobRow> rows;
      int64_t total = 0;
      if (Status s = store->BrowseJobs(q, &rows, &total); !s.ok()) return SendError(res, s);
      for (const auto& r : rows) {
        if (std::find(ids.begin(), ids.end(), r.id) == ids.end()) ids.push_back(r.id);
      }
    }
    std::vector<v1::Job> jobs;
    std::vector<v1::Result> results;
    std::vector<std::vector<std::string>> groups_of;
    std::string skipped = "[";
    for (const int64_t id : ids) {
      v1::Job job;
      v1::Result result;
      if (!core->GetJob(id, &job).ok() || !core->GetResult(id, &result).ok()) {
        skipped += skipped.size() > 1 ? "," : "";
        skipped += std::to_string(id);
        continue;
      }
      // the group: the scene with its seed cleared (seeds of one setting)
      v1::Scene scene;
      std::string key;
      if (store->GetScene(id, &scene).ok()) {
        scene.mutable_numerics()->set_seed(0);
        scene.set_name("");
        key = scene.SerializeAsString();
      }
      groups_of.push_back({key});
      jobs.push_back(std::move(job));
      results.push_back(std::move(result));
    }
    std::vector<const v1::Result*> pointers;
    for (const auto& r : results) pointers.push_back(&r);
    const auto groups = cli::GroupResults(groups_of, pointers);

    std::vector<std::string> keys;
    for (const auto& r : results) {
      for (const auto& k : cli::IndexKeys(r.segregation())) {
        if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
      }
    }
    std::string out = "{\"keys\":[";
    for (size_t k = 0; k < keys.size(); ++k) {
      out += k ? "," : "";
      out += JsonString(keys[k]);
    }
    out += "],\"skipped\":" + skipped + "],\"jobs\":[";
    std::map<int64_t, size_t> index_of;
    for (size_t k = 0; k < jobs.size(); ++k) {
      index_of[jobs[k].id()] = k;
      const v1::Segregation& seg = results[k].segregation();
      std::string values = "{";
      for (int c = 0; c < seg.classes_size(); ++c) {
        const auto& cls = seg.classes(c);
        values += values.size() > 1 ? "," : "";
        values += JsonString(analysis::SegregationKey(c + 1)) + ":{\"value\":" +
                  (cls.has_segregation_index() ? JsonNumber(cls.segregation_index())
                                               : std::string("null")) +
                  ",\"low_count\":" + (cls.low_count() ? "true" : "false") + "}";
      }
      for (const auto& p : seg.percolation()) {
        values += values.size() > 1 ? "," : "";
        values += JsonString(analysis::PercolationKey(p)) +
                  ":{\"value\":" + (p.has_a() ? JsonNumber(p.a()) : std::string("null")) +
                  ",\"low_count\":" + (p.low_count() ? "true" : "false") + "}";
      }
      out += k ? "," : "";
      out += std::string("{\"id\":") + std::to_string(jobs[k].id()) +
             ",\"name\":" + JsonString(jobs[k].name()) +
             ",\"labels\":" + Labels(ToMap(jobs[k].labels())) + ",\"values\":" + values + "}}";
    }
    out += "],\"groups\":[";
    std::vector<cli::Material> materials;
    for (size_t g = 0; g < groups.size(); ++g) {
      const auto& group = groups[g];
      const v1::Job& first = jobs[index_of[group.job_ids.front()]];
      // short: the figures' legends show it
      std::string label = "job " + std::to_string(first.id());
      if (group.job_ids.size() > 1) {
        label += " (" + std::to_string(group.job_ids.size()) + " seeds)";
      } else {
        label += " " + first.name().substr(0, 16);
      }
      out += g ? "," : "";
      out += std::string("{\"label\":") + JsonString(label) + ",\"job_ids\":[";
      for (size_t k = 0; k < group.job_ids.size(); ++k) {
        out += k ? "," : "";
        out += std::to_string(group.job_ids[k]);
      }
      out += "],\"stats\":{";
      bool comma = false;
      for (const auto& [key, s] : group.stats) {
        out += comma ? "," : "";
        out += JsonString(key) + ":{\"n\":" + std::to_string(s.n) +
               ",\"mean\":" + JsonNumber(s.mean) + ",\"sd\":" + JsonNumber(s.sd) +
               ",\"low_count\":" + std::to_string(s.low_count) + "}";
        comma = true;
      }
      out += "}}";
      // the group's means ± sd in the figures: its runs merged
      std::vector<cli::Material> runs;
      for (int64_t id : group.job_ids) {
        cli::Material& run = runs.emplace_back();
        // (the legend adds a merged group's runs)
        run.label = group.job_ids.size() > 1 ? "job " + std::to_string(first.id()) : label;
        run.source = "job " + std::to_string(id);
        run.seg = results[index_of[id]].segregation();
      }
      cli::Material m;
      std::string error;
      if (!cli::MergeRuns(runs, &m, &error)) m = runs.front();  // (a setting's runs share the grid)
      materials.push_back(std::move(m));
    }
    out += "],\"figures\":[";
    if (!materials.empty()) {
      out +=
          "{\"file\":\"fig5_segregation_index.svg\",\"title\":\"I_seg per class (Fig. 5)\","
          "\"svg\":" +
          JsonString(cli::SegregationIndexSvg(materials)) + "}";
      out +=
          ",{\"file\":\"fig8_percolation.svg\",\"title\":\"a_ij per pair (Fig. 8)\","
          "\"svg\":" +
          JsonString(cli::PercolationSvg(materials)) + "}";
    }
    SendJson(res, out + "]}");
  }

  void Download(int64_t id, const std::string& path, httplib::Response& res) {
    auto source = std::make_shared<ArtifactSource>();
    if (Status s = core->OpenArtifact(id, path, source.get()); !s.ok()) return SendError(res, s);
    const std::string name = path.substr(path.rfind('/') + 1);
    res.set_header("Content-Disposition", "attachment; filename=\"" + name + "\"");
    res.set_header("X-Content-SHA256", source->artifact.sha256());
    const std::string type = source->artifact.content_type().empty()
                                 ? "application/octet-stream"
                                 : source->artifact.content_type();
    if (source->file.empty()) return res.set_content(source->content, type);
    auto in = std::make_shared<std::ifstream>(source->file, std::ios::binary);
    if (!*in) return SendError(res, Internal("cannot read " + path));
    std::error_code ec;
    const auto size = std::filesystem::file_size(source->file, ec);
    if (ec) return SendError(res, Internal("cannot read " + path));
    res.set_content_provider(static_cast<size_t>(size), type,
                             [in](size_t offset, size_t length, httplib::DataSink& sink) {
                               std::string buffer(std::min(length, kChunk), '\0');
                               in->seekg(static_cast<std::streamoff>(offset));
                               in->read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
                               const auto got = static_cast<size_t>(in->gcount());
                               if (got == 0) return false;
                               return sink.write(buffer.data(), got);
                             });
  }

  void Login(const httplib::Request& req, httplib::Response& res) {
    const std::string token = Param(req, "token");
    Caller caller;
    if (token.empty() || !auth->Authenticate("Bearer " + token, std::nullopt, &caller).ok()) {
      res.status = 401;
      return res.set_content(WebLoginPage("unknown token"), "text/html; charset=utf-8");
    }
    res.set_header("Set-Cookie", std::string(kCookie) + "=" + token +
                                     "; Path=/; HttpOnly; SameSite=Strict" +
                                     (tls ? "; Secure" : ""));
    res.set_redirect("/", 303);
  }

  void Routes() {
    httplib::Server& s = *http;
    const auto page = [this](const std::string& name, const std::string& title) {
      return [this, name, title](const httplib::Request& req, httplib::Response& res) {
        if (!Authorize(req, res, true)) return;
        res.set_content(WebPage(name, title), "text/html; charset=utf-8");
      };
    };
    s.Get("/", page("jobs", "Jobs"));
    s.Get(R"(/job/(\d+))", page("job", "Job"));
    s.Get("/compare", page("compare", "Compare"));
    s.Get("/static/app.js", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(WebScript(), "text/javascript; charset=utf-8");
    });
    s.Get("/static/style.css", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(WebStyle(), "text/css; charset=utf-8");
    });
    s.Get("/login", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(WebLoginPage(""), "text/html; charset=utf-8");
    });
    s.Post("/login",
           [this](const httplib::Request& req, httplib::Response& res) { Login(req, res); });
    s.Get("/api/jobs", [this](const httplib::Request& req, httplib::Response& res) {
      if (Authorize(req, res, false)) Jobs(req, res);
    });
    s.Get("/api/facets", [this](const httplib::Request& req, httplib::Response& res) {
      if (Authorize(req, res, false)) Facets(res);
    });
    s.Get(R"(/api/jobs/(\d+))", [this](const httplib::Request& req, httplib::Response& res) {
      if (Authorize(req, res, false)) Job(ToInt(req.matches[1], 0), res);
    });
    s.Get("/api/compare", [this](const httplib::Request& req, httplib::Response& res) {
      if (Authorize(req, res, false)) Compare(req, res);
    });
    s.Get(R"(/download/(\d+)/(.+))", [this](const httplib::Request& req, httplib::Response& res) {
      if (Authorize(req, res, false)) Download(ToInt(req.matches[1], 0), req.matches[2], res);
    });
  }
};

WebServer::WebServer(JobManager* core, Store* store, const Authenticator* auth)
    : impl_(std::make_unique<Impl>()) {
  impl_->core = core;
  impl_->store = store;
  impl_->auth = auth;
}

WebServer::~WebServer() { Stop(); }

Status WebServer::Start(const WebOptions& options, int* port) {
  const size_t colon = options.listen.rfind(':');
  if (colon == std::string::npos) {
    return InvalidArgument("--http " + options.listen + ": expected ADDR:PORT");
  }
  std::string host = options.listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  const int64_t wanted = ToInt(options.listen.substr(colon + 1), -1);
  if (wanted < 0 || wanted > 65535) {
    return InvalidArgument("--http " + options.listen + ": expected ADDR:PORT");
  }
  if (!options.tls_cert.empty() && !options.tls_key.empty()) {
    auto ssl =
        std::make_unique<httplib::SSLServer>(options.tls_cert.c_str(), options.tls_key.c_str());
    if (!ssl->is_valid()) return FailedPrecondition("--http: cannot load --tls-cert/--tls-key");
    impl_->http = std::move(ssl);
    impl_->tls = true;
  } else {
    impl_->http = std::make_unique<httplib::Server>();
  }
  impl_->Routes();
  if (wanted == 0) {
    *port = impl_->http->bind_to_any_port(host);
    if (*port <= 0) return FailedPrecondition("cannot listen on " + options.listen + " (--http)");
  } else {
    if (!impl_->http->bind_to_port(host, static_cast<int>(wanted))) {
      return FailedPrecondition("cannot listen on " + options.listen + " (--http)");
    }
    *port = static_cast<int>(wanted);
  }
  impl_->thread = std::thread([this] { impl_->http->listen_after_bind(); });
  return OkStatus();
}

void WebServer::Stop() {
  if (!impl_ || !impl_->http) return;
  impl_->http->stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->http.reset();
}

}  // namespace segfill::server
