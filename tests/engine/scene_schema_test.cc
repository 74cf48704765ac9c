#include "scene_schema.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "model.h"
#include "scene_io.h"

namespace segfill {
namespace {

using google::protobuf::util::MessageDifferencer;

std::vector<std::filesystem::path> ShippedSceneFiles() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(SEGFILL_SOURCE_DIR) + "/scenes")) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The issue at field, or null.
const SceneIssue* IssueAt(const std::vector<SceneIssue>& issues, const std::string& field) {
  for (const auto& issue : issues) {
    if (issue.field == field) return &issue;
  }
  return nullptr;
}

// json is refused with an issue at field; ParseSceneJson names it too.
void ExpectRefusedAt(const std::string& json, const std::string& field) {
  SCOPED_TRACE(json);
  const auto issues = CheckSceneJson(json);
  EXPECT_NE(IssueAt(issues, field), nullptr) << "want " << field << ", got\n"
                                             << FormatIssues(issues);
  v1::Scene scene;
  std::string error;
  EXPECT_FALSE(ParseSceneJson(json, &scene, &error));
  EXPECT_NE(error.find(field + ":"), std::string::npos) << error;
}

v1::Scene ExpectAccepted(const std::string& json) {
  SCOPED_TRACE(json);
  EXPECT_EQ(FormatIssues(CheckSceneJson(json)), "");
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(ParseSceneJson(json, &scene, &error)) << error;
  return scene;
}

std::string JsonError(const std::string& json) {
  const auto issues = CheckSceneJson(json);
  const SceneIssue* issue = IssueAt(issues, "json");
  return issue ? issue->reason : "(no json issue in: " + FormatIssues(issues) + ")";
}

TEST(SceneSchema, ABoolIsOnlyTrueOrFalse) {
  for (const char* value : {R"("yes")", "1", R"("true")", "0", "[]", "{}"}) {
    ExpectRefusedAt(std::string(R"({"output": {"write_vtk": )") + value + "}}", "output.write_vtk");
  }
  EXPECT_TRUE(ExpectAccepted(R"({"output": {"write_vtk": true}})").output().write_vtk());
  EXPECT_FALSE(ExpectAccepted(R"({"output": {"write_vtk": false}})").output().write_vtk());
  // null leaves a field unset
  EXPECT_FALSE(ExpectAccepted(R"({"output": {"write_vtk": null}})").output().write_vtk());
}

TEST(SceneSchema, ADoubleIsOnlyAJsonNumber) {
  for (const char* value : {R"("0.5")", R"("NaN")", R"("Infinity")", "true", "[0.5]"}) {
    ExpectRefusedAt(std::string(R"({"chute": {"feed_velocity": )") + value + "}}",
                    "chute.feed_velocity");
  }
  EXPECT_EQ(ExpectAccepted(R"({"chute": {"feed_velocity": 0.5}})").chute().feed_velocity(), 0.5);
  EXPECT_EQ(ExpectAccepted(R"({"chute": {"feed_velocity": 5e-1}})").chute().feed_velocity(), 0.5);
}

TEST(SceneSchema, A64BitIntegerMayBeADecimalString) {
  EXPECT_EQ(ExpectAccepted(R"({"numerics": {"seed": "12"}})").numerics().seed(), 12u);
  EXPECT_EQ(ExpectAccepted(R"({"numerics": {"seed": 12}})").numerics().seed(), 12u);
  EXPECT_EQ(ExpectAccepted(R"({"chute": {"particle_count": "3000"}})").chute().particle_count(),
            3000);
  ExpectRefusedAt(R"({"numerics": {"seed": -1}})", "numerics.seed");
  ExpectRefusedAt(R"({"numerics": {"seed": "-1"}})", "numerics.seed");
  ExpectRefusedAt(R"({"numerics": {"seed": 1.5}})", "numerics.seed");
  ExpectRefusedAt(R"({"numerics": {"seed": "12.5"}})", "numerics.seed");
  ExpectRefusedAt(R"({"numerics": {"seed": "0x10"}})", "numerics.seed");
  ExpectRefusedAt(R"({"numerics": {"seed": "twelve"}})", "numerics.seed");
  ExpectRefusedAt(R"({"numerics": {"seed": true}})", "numerics.seed");
}

TEST(SceneSchema, A32BitIntegerIsAWholeNumberInRange) {
  ExpectRefusedAt(R"({"analysis": {"x_sections": 1.5}})", "analysis.x_sections");
  ExpectRefusedAt(R"({"analysis": {"x_sections": 1e30}})", "analysis.x_sections");
  ExpectRefusedAt(R"({"analysis": {"x_sections": 2147483648}})", "analysis.x_sections");
  ExpectRefusedAt(R"({"analysis": {"x_sections": "9"}})", "analysis.x_sections");
  ExpectRefusedAt(R"({"numerics": {"threads": -2147483649}})", "numerics.threads");
  EXPECT_EQ(ExpectAccepted(R"({"analysis": {"x_sections": 9}})").analysis().x_sections(), 9);
  EXPECT_EQ(ExpectAccepted(R"({"analysis": {"x_sections": 9.0}})").analysis().x_sections(), 9);
  EXPECT_EQ(ExpectAccepted(R"({"numerics": {"threads": 2147483647}})").numerics().threads(),
            2147483647);
}

TEST(SceneSchema, AnEnumIsOneOfItsNamesOrNumbers) {
  ExpectRefusedAt(R"({"analysis": {"normalization": 7}})", "analysis.normalization");
  ExpectRefusedAt(R"({"analysis": {"normalization": "NORMALIZATION_MAGIC"}})",
                  "analysis.normalization");
  ExpectRefusedAt(R"({"analysis": {"normalization": 1.5}})", "analysis.normalization");
  ExpectRefusedAt(R"({"rolling": {"model": true}})", "rolling.model");
  EXPECT_EQ(ExpectAccepted(R"({"analysis": {"normalization": 2}})").analysis().normalization(),
            v1::NORMALIZATION_TOTAL);
  EXPECT_EQ(ExpectAccepted(R"({"analysis": {"normalization": "NORMALIZATION_TOTAL"}})")
                .analysis()
                .normalization(),
            v1::NORMALIZATION_TOTAL);
  const auto issues = CheckSceneJson(R"({"analysis": {"normalization": "NORMALIZATION_MAGIC"}})");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].reason.find("NORMALIZATION_ROW"), std::string::npos) << issues[0].reason;
}

TEST(SceneSchema, AnUnknownFieldIsNamedWithTheNearestKnownOne) {
  const std::string json = R"({"chute": {"feed_velocty": 0.5}})";
  ExpectRefusedAt(json, "chute.feed_velocty");
  const auto issues = CheckSceneJson(json);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].reason.find("did you mean 'feed_velocity'"), std::string::npos)
      << issues[0].reason;
  ExpectRefusedAt(R"({"materials": [{}, {"colour": "clear"}]})", "materials[1].colour");
  ExpectRefusedAt(R"({"analysis": {"ranges": [{"first": 1, "step": 1}]}})",
                  "analysis.ranges[0].step");
  // lowerCamelCase is protobuf's JSON name: accepted
  EXPECT_EQ(ExpectAccepted(R"({"chute": {"feedVelocity": 0.5}})").chute().feed_velocity(), 0.5);
}

TEST(SceneSchema, WrongShapesAreNamed) {
  ExpectRefusedAt(R"({"materials": {"name": "m"}})", "materials");
  ExpectRefusedAt(R"({"materials": [null]})", "materials[0]");
  ExpectRefusedAt(R"({"chute": [1, 2]})", "chute");
  ExpectRefusedAt(R"({"name": 5})", "name");
  ExpectRefusedAt(R"({"analysis": {"class_edges": [0, "4 mm"]}})", "analysis.class_edges[1]");
}

TEST(SceneSchema, SyntaxErrorsNameTheLineAndColumn) {
  // the comma on line 3 before the '}' at column 26
  const std::string json = "{\n  \"name\": \"x\",\n  \"numerics\": {\"seed\": 1,}\n}";
  const std::string error = JsonError(json);
  EXPECT_NE(error.find("line 3, column 26"), std::string::npos) << error;
  v1::Scene scene;
  std::string parse_error;
  EXPECT_FALSE(ParseSceneJson(json, &scene, &parse_error));
  EXPECT_NE(parse_error.find("line 3"), std::string::npos) << parse_error;

  EXPECT_NE(JsonError("{\"name\": \"x\"\n\n  \"seed\": 1}").find("line 3, column 3"),
            std::string::npos)
      << JsonError("{\"name\": \"x\"\n\n  \"seed\": 1}");
  EXPECT_NE(JsonError(R"({"analysis": {"class_edges": [0, 0.004,]}})").find("line 1"),
            std::string::npos);
}

TEST(SceneSchema, RefusesWhatProtobufWouldTake) {
  for (const char* json : {R"({"name": "a", "name": "b"})",           // a key twice
                           R"({"chute": {"width": 1, "width": 2}})",  // nested, twice
                           "{'name': 'x'}",                           // single quotes
                           R"({name: "x"})",                          // a bare key
                           R"({"name": "x",})",                       // trailing comma
                           R"({"name": "x" /* comment */})",          // a comment
                           R"({"gravity": {"z": NaN}})",              // NaN
                           R"({"gravity": {"z": -Infinity}})",        // Infinity
                           R"({"numerics": {"seed": 01}})",           // a leading zero
                           R"({"numerics": {"seed": +1}})",           // a plus sign
                           R"({"numerics": {"seed": 1.}})",           // no digit after '.'
                           "{\"name\": \"a\tb\"}",                    // a raw tab in a string
                           R"({"name": "a\qb"})",                     // a bad escape
                           R"({"name": "x"} {"name": "y"})",          // two values
                           "",
                           " \n",
                           "{",
                           "}",
                           "[]",
                           "42",
                           "null",
                           R"("scene")"}) {
    const auto issues = CheckSceneJson(json);
    EXPECT_NE(IssueAt(issues, "json"), nullptr) << json << "\n" << FormatIssues(issues);
    v1::Scene scene;
    std::string error;
    EXPECT_FALSE(ParseSceneJson(json, &scene, &error)) << json;
  }
  EXPECT_NE(JsonError(R"({"name": "a", "name": "b"})").find("given twice"), std::string::npos);
}

TEST(SceneSchema, DeepNestingIsRefusedWithoutACrash) {
  const int depth = 2000;
  const std::string arrays = std::string(depth, '[') + std::string(depth, ']');
  std::string objects;
  for (int k = 0; k < depth; ++k) objects += R"({"a":)";
  objects += "1" + std::string(depth, '}');
  for (const std::string& json :
       {arrays, objects, R"({"analysis": )" + arrays + "}", R"({"chute": )" + objects + "}"}) {
    const std::string error = JsonError(json);
    EXPECT_NE(error.find("nested deeper"), std::string::npos) << error;
    v1::Scene scene;
    std::string parse_error;
    EXPECT_FALSE(ParseSceneJson(json, &scene, &parse_error));
  }
}

TEST(SceneSchema, EveryShippedSceneIsAccepted) {
  const auto files = ShippedSceneFiles();
  EXPECT_GE(files.size(), 7u);
  for (const auto& file : files) {
    EXPECT_EQ(FormatIssues(CheckSceneJson(ReadText(file))), "") << file;
    v1::Scene scene;
    std::string error;
    EXPECT_TRUE(LoadSceneFile(file, &scene, &error)) << error;
  }
}

void ExpectRoundTrip(const v1::Scene& scene, const std::string& what) {
  for (const std::string& json : {SceneToJson(scene), CanonicalSceneJson(scene)}) {
    SCOPED_TRACE(what + ": " + json.substr(0, 2000));
    EXPECT_EQ(FormatIssues(CheckSceneJson(json)), "");
    v1::Scene back;
    std::string error;
    ASSERT_TRUE(ParseSceneJson(json, &back, &error)) << error;
    std::string diff;
    MessageDifferencer differencer;
    differencer.ReportDifferencesToString(&diff);
    EXPECT_TRUE(differencer.Compare(scene, back)) << diff;
    EXPECT_EQ(CanonicalSceneJson(back), CanonicalSceneJson(scene));
  }
}

TEST(SceneSchema, WhatProtobufPrintsParsesBackUnchanged) {
  for (const auto& file : ShippedSceneFiles()) {
    v1::Scene scene;
    std::string error;
    ASSERT_TRUE(LoadSceneFile(file, &scene, &error)) << error;
    ExpectRoundTrip(scene, file.filename().string());
    // every default written out, and the compiled scene's resolved numerics
    ExpectRoundTrip(NormalizeScene(scene), file.filename().string() + " normalised");
    Model model;
    std::vector<SceneIssue> issues;
    ASSERT_TRUE(CompileModel(scene, file.parent_path(), &model, &issues,
                             CompileOptions{.pack_chute = false}))
        << FormatIssues(issues);
    ExpectRoundTrip(model.scene, file.filename().string() + " resolved");
  }
}

TEST(SceneSchema, EveryKindOfFieldRoundTrips) {
  v1::Scene scene;
  scene.set_name("all \"kinds\" \\ \xc3\xa9");
  scene.set_description("line\nbreak\ttab");
  auto* m = scene.add_materials();
  m->set_name("m");
  m->set_density(2500);
  m->set_youngs_modulus(1e300);
  m->set_poisson_ratio(-0.999);
  m->set_alpha(4e-300);
  auto* p = scene.add_particles();
  p->mutable_position()->set_x(-1e-310);  // subnormal
  p->mutable_velocity()->set_z(-0.1);
  p->set_diameter(0.1 + 0.2);
  p->set_material("m");
  auto* box = scene.add_walls()->mutable_box();
  box->mutable_min()->set_x(-1);
  box->mutable_max()->set_x(1);
  box->set_open_top(true);
  scene.add_walls()->mutable_plane()->mutable_normal()->set_z(1);
  scene.mutable_gravity();  // present but zero
  scene.mutable_rolling()->set_model(v1::ROLLING_EPSD);
  scene.mutable_chute()->set_particle_count(9007199254740992);  // 2^53
  scene.mutable_chute()->set_exit_height(0.0);                  // present but zero
  scene.mutable_numerics()->set_threads(-2147483647 - 1);
  scene.mutable_numerics()->set_accuracy(v1::ACCURACY_FINE);
  scene.mutable_numerics()->set_time_step(1e-7);
  scene.mutable_numerics()->mutable_end()->set_hold_time(0.0);
  scene.mutable_output()->set_energy_balance(false);
  scene.mutable_analysis()->add_class_edges(0);
  scene.mutable_analysis()->add_class_edges(1e-3);
  scene.mutable_analysis()->add_ranges()->set_last(2147483647);
  scene.mutable_analysis()->set_normalization(v1::NORMALIZATION_TOTAL);
  scene.set_particles_csv("beds/bed 1.csv");
  for (uint64_t seed : {uint64_t{0}, uint64_t{1}, uint64_t{1} << 53}) {
    scene.mutable_numerics()->set_seed(seed);
    ExpectRoundTrip(scene, "seed " + std::to_string(seed));
  }
}

TEST(SceneSchema, A64BitSeedRoundTrips) {
  // protobuf prints a uint64 as a decimal string, exact beyond 2^53
  v1::Scene scene;
  std::string error;
  ASSERT_TRUE(LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/demo-glass-beads.json",
                            &scene, &error))
      << error;
  for (uint64_t seed : {(uint64_t{1} << 53) + 1, uint64_t{0xfedcba9876543210}, ~uint64_t{0}}) {
    scene.mutable_numerics()->set_seed(seed);
    ExpectRoundTrip(scene, "seed " + std::to_string(seed));
  }
}

}  // namespace
}  // namespace segfill
