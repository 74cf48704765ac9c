// A second user, on the same machine but without access to the daemon's data
// directory (the CLI runs as `nobody` when the test runs as root), gets
// everything a local user gets: a job's files fetched and checked, analyze
// and report of remote jobs, their contact traces summarised, submissions
// as records (a cache hit keeps its own name and labels), labels and notes,
// resubmit --set, grouped tables.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "daemon_harness.h"
#include "server/sha256.h"
#include "vtk_xml.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Struct;

constexpr uid_t kNobody = 65534;

Struct ParseJson(const std::string& text) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &s);
  EXPECT_TRUE(status.ok()) << status.message() << ": " << text;
  return s;
}

std::vector<Struct> JsonLines(const std::string& text) {
  std::vector<Struct> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) rows.push_back(ParseJson(line));
  return rows;
}

// a JSON number, or a 64-bit integer that protobuf's JSON writes as a string
double NumberOf(const google::protobuf::Value& v) {
  return v.kind_case() == google::protobuf::Value::kStringValue ? std::stod(v.string_value())
                                                                : v.number_value();
}

int64_t JobIdOf(const std::string& out) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex("job (\\d+)"))) return 0;
  return std::stoll(m[1]);
}

// the small scene with its outputs asked for (a string edit of its opening)
std::string SceneWithOutputs(double max_time, int seed) {
  std::string json = SmallSceneJson(max_time, false, seed);
  const std::string head = R"({"name": "small",)";
  return R"({"name": "small", "output": {"write_vtk": true, "snapshot_interval": 0.02},)" +
         json.substr(head.size());
}

class RemoteTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(FreshDir("remote"));
    daemon_ = new Daemon(*dir_ / "daemon");
    fs::create_directories(daemon_->dir());
    ASSERT_TRUE(daemon_->Start({"--workers", "2"})) << daemon_->log();
    // the second user's own folder, nothing of the daemon's in it
    home_ = new fs::path(*dir_ / "client");
    fs::create_directories(*home_);
    if (geteuid() == 0) {
      fs::permissions(*dir_, fs::perms::others_exec | fs::perms::owner_all, fs::perm_options::add);
      ASSERT_EQ(chown(home_->c_str(), kNobody, kNobody), 0);
    }
  }
  static void TearDownTestSuite() {
    delete daemon_;
    delete home_;
    delete dir_;
  }
  static bool OtherUser() { return geteuid() == 0; }
  // segfill as the second user, from its folder
  static CommandResult Remote(const std::vector<std::string>& args) {
    std::vector<std::string> argv;
    if (OtherUser()) {
      argv = {"/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "--"};
    }
    argv.push_back(SEGFILL_CLI_PATH);
    argv.insert(argv.end(), args.begin(), args.end());
    return RunCommand(argv, {{"SEGFILL_SERVER", daemon_->address()},
                             {"HOME", home_->string()},
                             {"XDG_CACHE_HOME", (*home_ / "cache").string()}});
  }
  static fs::path WriteScene(const std::string& name, const std::string& json) {
    const fs::path path = *home_ / name;
    std::ofstream(path) << json;
    if (OtherUser()) (void)chown(path.c_str(), kNobody, kNobody);
    return path;
  }
  static v1::Result Result(int64_t id) {
    auto stub = daemon_->Stub();
    v1::GetResultRequest req;
    req.set_job_id(id);
    v1::Result result;
    const grpc::Status s = stub->GetResult(Context().get(), req, &result);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return result;
  }
  static v1::Job Job(int64_t id) {
    auto stub = daemon_->Stub();
    v1::GetJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    EXPECT_TRUE(stub->GetJob(Context().get(), req, &job).ok());
    return job;
  }
  // submits and waits; the job number
  static int64_t SubmitWait(const fs::path& scene, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {"submit", scene.string(), "--wait", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const CommandResult r = Remote(args);
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return JobIdOf(r.out);
  }
  static fs::path* dir_;
  static fs::path* home_;
  static Daemon* daemon_;
};
fs::path* RemoteTest::dir_ = nullptr;
fs::path* RemoteTest::home_ = nullptr;
Daemon* RemoteTest::daemon_ = nullptr;

TEST_F(RemoteTest, TheSecondUserCannotReadTheDataDir) {
  if (!OtherUser()) GTEST_SKIP() << "needs root to run the client as another user";
  const CommandResult r =
      RunCommand({"/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "--",
                  "/bin/ls", daemon_->data_dir().string()});
  EXPECT_NE(r.exit_code, 0) << "the data dir is the daemon's alone: " << r.out;
}

TEST_F(RemoteTest, FetchesTheBedAndItsVtk) {
  const int64_t id = SubmitWait(WriteScene("vtk.json", SceneWithOutputs(0.06, 1)));
  ASSERT_GT(id, 0);
  const v1::Result result = Result(id);
  // the result says which files the run kept, the scene's outputs among them
  std::vector<std::string> paths;
  for (const auto& a : result.artifacts()) paths.push_back(a.path());
  for (const char* p : {"bed.csv", "scene.json", "summary.json", "bed.vtp",
                        "snapshots/snapshots.pvd", "snapshots/snapshot_0000.vtp",
                        "figures/fig5_segregation_index.svg", "figures/index.html"}) {
    EXPECT_NE(std::find(paths.begin(), paths.end(), p), paths.end()) << p;
  }
  const fs::path out = *home_ / "fetched";
  CommandResult r = Remote({"fetch", std::to_string(id), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // the bed is the one the database holds
  EXPECT_EQ(server::Sha256FileHex(out / "bed.csv").value_or(""), result.bed_sha256());
  // the final bed's VTK: well-formed XML, a point and a vertex cell per particle
  std::string error;
  const auto vtp = ParseXmlFile(out / "bed.vtp", &error);
  ASSERT_TRUE(vtp) << error;
  const auto pieces = vtp->Find("Piece");
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_EQ(std::stoll(pieces[0]->Attribute("NumberOfPoints")), result.bed_particles());
  EXPECT_EQ(std::stoll(pieces[0]->Attribute("NumberOfVerts")), result.bed_particles());
  // the snapshot collection names files that came along
  const auto pvd = ParseXmlFile(out / "snapshots" / "snapshots.pvd", &error);
  ASSERT_TRUE(pvd) << error;
  const auto sets = pvd->Find("DataSet");
  ASSERT_GE(sets.size(), 2u);
  for (const XmlElement* set : sets) {
    EXPECT_TRUE(fs::exists(out / "snapshots" / set->Attribute("file"))) << set->Attribute("file");
  }
  // a file that exists there is not fetched again; a path outside the job is refused
  r = Remote({"fetch", std::to_string(id), "--out", out.string(), "--path", "bed.csv"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = Remote({"fetch", std::to_string(id), "--out", out.string(), "--path", "../segfill.db"});
  EXPECT_NE(r.exit_code, 0);
  auto stub = daemon_->Stub();
  v1::FetchArtifactRequest req;
  req.set_job_id(id);
  req.set_path("../../segfill.db");
  const auto ctx = Context();  // lives as long as the stream
  auto reader = stub->FetchArtifact(ctx.get(), req);
  v1::ArtifactChunk chunk;
  EXPECT_FALSE(reader->Read(&chunk));
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

// 12,000 spheres in a lattice, run for 50 steps: a bed.csv of more than 1 MiB
std::string LatticeSceneJson() {
  std::ostringstream s;
  s.precision(17);
  s << GlassSceneHeadJson("lattice", 0.5, 0.1, 0.5);
  for (int k = 0; k < 12000; ++k) {
    s << (k ? ", " : "") << R"({"position": {"x": )" << 0.0025 + 0.005 * (k % 100) << R"(, "y": )"
      << 0.0025 + 0.005 * ((k / 100) % 20) << R"(, "z": )" << 0.0025 + 0.005 * (k / 2000)
      << R"(}, "diameter": 0.004, "material": "glass"})";
  }
  s << R"(], "numerics": {"end": {"max_time": 0.001}}})";
  return s.str();
}

TEST_F(RemoteTest, StreamsAFileInChunks) {
  const int64_t id = SubmitWait(WriteScene("lattice.json", LatticeSceneJson()));
  ASSERT_GT(id, 0);
  auto stub = daemon_->Stub();
  v1::FetchArtifactRequest req;
  req.set_job_id(id);
  req.set_path("bed.csv");
  const auto ctx = Context();  // lives as long as the stream
  auto reader = stub->FetchArtifact(ctx.get(), req);
  v1::ArtifactChunk chunk;
  std::string bytes;
  v1::Artifact artifact;
  int chunks = 0;
  while (reader->Read(&chunk)) {
    if (chunks == 0) artifact = chunk.artifact();
    EXPECT_EQ(chunk.has_artifact(), chunks == 0) << "the first chunk names the file";
    EXPECT_EQ(chunk.offset(), static_cast<int64_t>(bytes.size()));
    EXPECT_LE(chunk.data().size(), size_t{1} << 20);
    bytes += chunk.data();
    ++chunks;
  }
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_GT(artifact.size_bytes(), int64_t{1} << 20);
  EXPECT_GE(chunks, 2);
  EXPECT_EQ(static_cast<int64_t>(bytes.size()), artifact.size_bytes());
  EXPECT_EQ(server::Sha256Hex(bytes), Result(id).bed_sha256());
  // a resumed download starts at its offset
  req.set_offset(artifact.size_bytes() - 100);
  const auto tail_ctx = Context();
  auto tail = stub->FetchArtifact(tail_ctx.get(), req);
  std::string rest;
  while (tail->Read(&chunk)) rest += chunk.data();
  ASSERT_TRUE(tail->Finish().ok());
  EXPECT_EQ(rest, bytes.substr(bytes.size() - 100));
}

TEST_F(RemoteTest, AnalyzesAndReportsARemoteJob) {
  const int64_t id = SubmitWait(WriteScene("analyze.json", SmallSceneJson(0.05, false, 3)),
                                {"--label", "study=report"});
  ASSERT_GT(id, 0);
  // analyze JOB uses the job's own settings: the same analysis as the result
  CommandResult r = Remote({"analyze", std::to_string(id), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct analyzed = ParseJson(r.out);
  r = Remote({"result", std::to_string(id), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct result = ParseJson(r.out);
  const auto& stored = result.fields().at("segregation").struct_value().fields().at("classes");
  const auto& local = analyzed.fields().at("classes");
  ASSERT_EQ(stored.list_value().values_size(), local.list_value().values_size());
  for (int c = 0; c < local.list_value().values_size(); ++c) {
    const auto& a = local.list_value().values(c).struct_value().fields();
    const auto& b = stored.list_value().values(c).struct_value().fields();
    EXPECT_EQ(a.at("count").number_value(), b.at("count").number_value()) << c;
    EXPECT_EQ(a.at("segregation_index").DebugString(), b.at("segregation_index").DebugString())
        << c;
  }
  // report JOB and report --label K=V: figures from fetched files
  r = Remote({"report", std::to_string(id), "--out", (*home_ / "report1").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(*home_ / "report1" / "fig5_segregation_index.svg"));
  r = Remote({"report", "--label", "study=report", "--out", (*home_ / "report2").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(*home_ / "report2" / "index.html"));
  // a job that does not exist is one clear line
  r = Remote({"analyze", "9999"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("9999"), std::string::npos) << r.err;
}

// segfill trace summarize JOB: the job's traces.csv, kept as a file of kind
// "trace", fetched into the cache and summarised; a job whose scene traces
// nothing says so
TEST_F(RemoteTest, SummarizesARemoteJobsContactTraces) {
  const std::string json = SmallSceneJson(0.08, false, 9);
  const std::string head = R"({"name": "small",)";
  const int64_t id = SubmitWait(WriteScene(
      "traced.json", std::string(R"({"name": "small", "output": {"trace_interval": 5,)") +
                         R"( "traces": [{"particle": 0, "any_wall": true}]},)" +
                         json.substr(head.size())));
  ASSERT_GT(id, 0);
  const v1::Result result = Result(id);
  std::string kind;
  for (const auto& a : result.artifacts())
    if (a.path() == "traces.csv") kind = a.kind();
  EXPECT_EQ(kind, "trace");
  CommandResult r = Remote({"trace", "summarize", std::to_string(id), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct summary = ParseJson(r.out);
  const auto& contacts = summary.fields().at("contacts").list_value();
  ASSERT_GT(contacts.values_size(), 0) << r.out;
  const auto& floor = contacts.values(0).struct_value().fields();
  EXPECT_EQ(floor.at("i").number_value(), 0);
  EXPECT_EQ(floor.at("wall").string_value(), "container.floor");
  EXPECT_GT(floor.at("peak_overlap").number_value(), 0.0);
  const int64_t untraced = SubmitWait(WriteScene("untraced.json", SmallSceneJson(0.05, false, 10)));
  r = Remote({"trace", "summarize", std::to_string(untraced)});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("kept no traces.csv"), std::string::npos) << r.err;
}

TEST_F(RemoteTest, ACacheHitKeepsItsSubmissionsLabels) {
  const fs::path scene = WriteScene("cache.json", SmallSceneJson(0.05, false, 4));
  const int64_t first = SubmitWait(scene, {"--name", "first-study", "--label", "project=a"});
  CommandResult r = Remote(
      {"submit", scene.string(), "--name", "my-study", "--label", "project=thesis", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct response = ParseJson(r.out);
  EXPECT_TRUE(response.fields().at("cached").bool_value());
  const auto& job = response.fields().at("job").struct_value().fields();
  const int64_t second = static_cast<int64_t>(job.at("id").number_value());
  EXPECT_NE(second, first) << "a submission of its own";
  EXPECT_EQ(static_cast<int64_t>(job.at("result_job_id").number_value()), first);
  // list and the label filter see it, with its own name, labels and owner
  r = Remote({"list", "--label", "project=thesis", "--json"});
  const auto rows = JsonLines(r.out);
  ASSERT_EQ(rows.size(), 1u) << r.out;
  EXPECT_EQ(static_cast<int64_t>(rows[0].fields().at("id").number_value()), second);
  EXPECT_EQ(rows[0].fields().at("name").string_value(), "my-study");
  EXPECT_EQ(rows[0].fields().at("state").string_value(), "completed");
  if (OtherUser()) {
    EXPECT_EQ(rows[0].fields().at("owner").string_value(), "nobody");
  }
  // its result is the first job's
  EXPECT_EQ(Result(second).bed_sha256(), Result(first).bed_sha256());
  EXPECT_EQ(Result(second).run_job_id(), first);
  // the client it came from is on record
  const v1::Job record = Job(second);
  EXPECT_NE(record.client().command_line().find("my-study"), std::string::npos);
  EXPECT_FALSE(record.client().host().empty());
  // and the database has the row
  r = RunCommand(
      {"/usr/bin/sqlite3", "-readonly", daemon_->db().string(),
       "SELECT name, result_job_id, state FROM jobs WHERE id = " + std::to_string(second) + ";"});
  EXPECT_EQ(r.out, "my-study|" + std::to_string(first) + "|completed\n") << r.err;
}

TEST_F(RemoteTest, LabelsAndNoteAreEditedByTheOwner) {
  const int64_t id = SubmitWait(WriteScene("label.json", SmallSceneJson(0.05, false, 5)),
                                {"--label", "stage=draft"});
  CommandResult r = Remote({"label", std::to_string(id), "stage=final", "reviewer=ana", "--note",
                            "checked against the paper's Fig. 5", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct job = ParseJson(r.out);
  const auto& labels = job.fields().at("labels").struct_value().fields();
  EXPECT_EQ(labels.at("stage").string_value(), "final");
  EXPECT_EQ(labels.at("reviewer").string_value(), "ana");
  EXPECT_EQ(job.fields().at("note").string_value(), "checked against the paper's Fig. 5");
  r = Remote({"label", std::to_string(id), "--remove", "reviewer"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(Job(id).labels().contains("reviewer"));
  r = Remote({"list", "--label", "stage=final", "--json"});
  EXPECT_EQ(JsonLines(r.out).size(), 1u) << r.out;
  if (OtherUser()) {
    // root's client is another owner: refused
    r = Segfill(*daemon_, {"label", std::to_string(id), "stage=mine"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("PERMISSION_DENIED"), std::string::npos) << r.err;
  }
}

TEST_F(RemoteTest, ResubmitChangesTheScene) {
  const int64_t id = SubmitWait(WriteScene("resubmit.json", SmallSceneJson(0.05, false, 6)),
                                {"--label", "project=resubmit"});
  CommandResult r = Remote({"resubmit", std::to_string(id), "--set", "numerics.seed=77", "--set",
                            "particles[0].diameter=0.005", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Struct response = ParseJson(r.out);
  ASSERT_TRUE(response.fields().contains("job")) << r.out;
  const auto& job = response.fields().at("job").struct_value().fields();
  ASSERT_TRUE(job.contains("id")) << r.out;
  const int64_t clone = static_cast<int64_t>(job.at("id").number_value());
  const auto& labels = job.at("labels").struct_value().fields();
  EXPECT_EQ(labels.at("resubmitted_from").string_value(), std::to_string(id));
  EXPECT_EQ(labels.at("project").string_value(), "resubmit");
  // the clone's stored scene has the changes and nothing else changed
  const fs::path out = *home_ / "clone";
  r = Remote({"fetch", std::to_string(clone), "--out", out.string(), "--path", "scene.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out / "scene.json");
  std::stringstream text;
  text << in.rdbuf();
  const Struct scene = ParseJson(text.str());
  EXPECT_EQ(NumberOf(scene.fields().at("numerics").struct_value().fields().at("seed")), 77);
  const auto& particles = scene.fields().at("particles").list_value();
  EXPECT_EQ(particles.values(0).struct_value().fields().at("diameter").number_value(), 0.005);
  EXPECT_EQ(particles.values(1).struct_value().fields().at("diameter").number_value(), 0.012);
  // a misspelt path names the field that exists
  r = Remote({"resubmit", std::to_string(id), "--set", "numerics.sed=1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("seed"), std::string::npos) << r.err;
}

TEST_F(RemoteTest, AJobsBedAsParticlesNamesItsParent) {
  const int64_t parent = SubmitWait(WriteScene("parent.json", SmallSceneJson(0.05, false, 8)));
  ASSERT_GT(parent, 0);
  const fs::path out = *home_ / "parent";
  CommandResult r =
      Remote({"fetch", std::to_string(parent), "--out", out.string(), "--kind", "bed"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // the settled bed, re-used as the particles of a scene next to it
  std::string json = SmallSceneJson(0.05, false, 9);
  const size_t from = json.find(R"("particles": [)");
  const size_t to = json.find("]", from);
  json.replace(from, to + 1 - from, R"("particles_csv": "bed.csv")");
  const int64_t child = SubmitWait(WriteScene("parent/child.json", json));
  ASSERT_GT(child, 0);
  // the first job whose bed it is (the small scene's bed does not depend on
  // its seed, so an earlier test's job may have the same)
  const int64_t named = Job(child).provenance().parent_job_id();
  ASSERT_GT(named, 0);
  EXPECT_LE(named, parent);
  EXPECT_EQ(Result(named).bed_sha256(), Result(parent).bed_sha256());
  EXPECT_EQ(Job(parent).provenance().parent_job_id(), 0);
  EXPECT_FALSE(Job(child).provenance().host().empty()) << "the host that ran it";
  EXPECT_FALSE(Job(child).provenance().engine_commit().empty());
}

TEST_F(RemoteTest, GroupedTableHasMeanAndSd) {
  // two groups of three jobs, each job's first particle dropped onto a
  // column of its own
  const double drop_x[2][3] = {{0.01, 0.03, 0.05}, {0.07, 0.02, 0.06}};
  std::map<std::string, std::vector<double>> iseg4;  // group -> I_seg of class 4
  for (int g = 0; g < 2; ++g) {
    for (int k = 0; k < 3; ++k) {
      std::string json = SmallSceneJson(0.05, false, 100 + 3 * g + k);
      const std::string from = R"({"x": 0.01, "y": 0.01, "z": 0.01})";
      ASSERT_NE(json.find(from), std::string::npos);
      json.replace(json.find(from), from.size(),
                   R"({"x": )" + std::to_string(drop_x[g][k]) + R"(, "y": 0.01, "z": 0.09})");
      const std::string group = g == 0 ? "A" : "B";
      const int64_t id = SubmitWait(WriteScene("group" + std::to_string(3 * g + k) + ".json", json),
                                    {"--label", "study=table", "--label", "group=" + group});
      const auto& cls = Result(id).segregation().classes(3);
      ASSERT_TRUE(cls.has_segregation_index());
      iseg4[group].push_back(cls.segregation_index());
    }
  }
  const CommandResult r =
      Remote({"table", "--label", "study=table", "--group-by", "group", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = JsonLines(r.out);
  ASSERT_EQ(rows.size(), 2u) << r.out;
  for (const Struct& row : rows) {
    const std::string group =
        row.fields().at("group").struct_value().fields().at("group").string_value();
    const std::vector<double>& x = iseg4.at(group);
    const double mean = (x[0] + x[1] + x[2]) / 3.0;
    double ss = 0.0;
    for (double v : x) ss += (v - mean) * (v - mean);
    const double sd = std::sqrt(ss / 2.0);
    const auto& s =
        row.fields().at("stats").struct_value().fields().at("I_seg_4").struct_value().fields();
    EXPECT_EQ(s.at("n").number_value(), 3);
    EXPECT_NEAR(s.at("mean").number_value(), mean, 1e-12 * std::abs(mean)) << group;
    EXPECT_NEAR(s.at("sd").number_value(), sd, 1e-9 * std::max(sd, 1.0)) << group;
    EXPECT_EQ(row.fields().at("jobs").number_value(), 3);
  }
  // a field of the jobs' scenes groups as a label does: six seeds, six groups
  const CommandResult by_seed =
      Remote({"table", "--label", "study=table", "--group-by", "numerics.seed", "--json"});
  ASSERT_EQ(by_seed.exit_code, 0) << by_seed.err;
  EXPECT_EQ(JsonLines(by_seed.out).size(), 6u) << by_seed.out;
  // the text table prints mean ± sd and flags the low counts of a 24-particle bed
  const CommandResult text = Remote({"table", "--label", "study=table", "--group-by", "group"});
  EXPECT_NE(text.out.find("±"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("* includes a class with too few particles"), std::string::npos)
      << text.out;
  // report --group-by: a material per group, named in the groups' order, its
  // I_seg the group's mean ± sd
  const fs::path out = *home_ / "grouped-report";
  const CommandResult rep = Remote({"report", "--label", "study=table", "--group-by", "group",
                                    "--label", "first", "--out", out.string()});
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  std::ifstream in(out / "index.html");
  std::stringstream html;
  html << in.rdbuf();
  EXPECT_NE(html.str().find("<td>first</td><td>3</td>"), std::string::npos) << html.str();
  EXPECT_NE(html.str().find("<td>group=B</td><td>3</td>"), std::string::npos) << html.str();
  for (const auto& [group, x] : iseg4) {
    const double mean = (x[0] + x[1] + x[2]) / 3.0;
    double ss = 0.0;
    for (double v : x) ss += (v - mean) * (v - mean);
    char cell[64];
    std::snprintf(cell, sizeof cell, "%.2f ± %.2f", mean, std::sqrt(ss / 2.0));
    EXPECT_NE(html.str().find(cell), std::string::npos) << group << ": " << cell;
  }
  // more names than groups is a usage error
  EXPECT_EQ(Remote({"report", "--label", "study=table", "--group-by", "group", "--label", "a",
                    "--label", "b", "--label", "c", "--out", out.string()})
                .exit_code,
            2);
}

// The in-thread executor keeps the same files as the child processes.
TEST(RemoteThreadExecutor, KeepsTheScenesOutputs) {
  Daemon daemon(FreshDir("remote-thread"));
  fs::create_directories(daemon.dir());
  ASSERT_TRUE(daemon.Start({"--executor", "thread"})) << daemon.log();
  auto stub = daemon.Stub();
  v1::SubmitJobRequest req;
  std::string error;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(SceneWithOutputs(0.06, 10), req.mutable_scene())
          .ok());
  v1::SubmitJobResponse resp;
  ASSERT_TRUE(stub->SubmitJob(Context().get(), req, &resp).ok());
  const v1::Job job = WaitForJob(stub.get(), resp.job().id(), [](const v1::Job& j) {
    return j.state() >= v1::JOB_STATE_COMPLETED;
  });
  ASSERT_EQ(job.state(), v1::JOB_STATE_COMPLETED) << daemon.log();
  v1::ListArtifactsRequest list;
  list.set_job_id(job.id());
  v1::ListArtifactsResponse files;
  ASSERT_TRUE(stub->ListArtifacts(Context().get(), list, &files).ok());
  std::vector<std::string> paths;
  for (const auto& a : files.artifacts()) paths.push_back(a.path());
  for (const char* p :
       {"bed.csv", "bed.vtp", "snapshots/snapshots.pvd", "snapshots/snapshot_0002.vtp"}) {
    EXPECT_NE(std::find(paths.begin(), paths.end(), p), paths.end()) << p;
  }
}

}  // namespace
}  // namespace segfill::testing
