// The real `segfill` binary: analyze on a small CSV, exit codes, report.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "analysis/segregation.h"
#include "command_line.h"

namespace {

namespace fs = std::filesystem;

using Result = segfill::testing::ShellResult;
using segfill::testing::ReadWholeFile;

class SegfillCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("segfill_cli_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // class 1 all in column 4, class 3 one per column, in every row
    std::ofstream csv(dir_ / "bed.csv");
    csv << "id,x,y,z,d,material\n";
    int id = 0;
    for (int z = 0; z < 8; ++z) {
      csv << id++ << "," << 0.35 << ",0.05," << 0.1 * z << ",0.002,glass\n";
      for (int x = 0; x < 9; ++x) {
        csv << id++ << "," << 0.05 + 0.1 * x << ",0.05," << 0.1 * z << ",0.010,glass\n";
      }
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result Run(const std::string& args) {
    return segfill::testing::RunShellCommand(std::string(SEGFILL_BIN) + " " + args, dir_);
  }

  fs::path dir_;
};

TEST_F(SegfillCli, AnalyzeJsonOnACsv) {
  const Result r = Run("analyze " + (dir_ / "bed.csv").string() + " --x-range 0,0.9 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  google::protobuf::Struct j;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(r.out, &j).ok()) << r.out;
  const auto& classes = j.fields().at("classes").list_value();
  ASSERT_EQ(classes.values_size(), 5);
  const auto iseg = [&](int c) -> const google::protobuf::Value& {
    return classes.values(c).struct_value().fields().at("segregation_index");
  };
  EXPECT_NEAR(iseg(0).number_value(), 2.0 * (100.0 - 100.0 / 9.0) / 9.0, 1e-9);
  EXPECT_TRUE(iseg(1).has_null_value());
  EXPECT_NEAR(iseg(2).number_value(), 0.0, 1e-9);
  EXPECT_EQ(classes.values(0).struct_value().fields().at("count").kind_case(),
            google::protobuf::Value::kNumberValue);
  EXPECT_NEAR(j.fields().at("z_top").number_value(), 0.7, 1e-12);
}

// a heap of 10 mm spheres stacked under 30 degree flanks from x = 0.45 m,
// and the fixture's flat bed: the heap has its angle, the flat bed none
TEST_F(SegfillCli, AnalyzeReposeAngle) {
  std::ofstream csv(dir_ / "heap.csv");
  csv << "x,z,d\n";
  for (double x = 0.005; x < 0.9; x += 0.01) {
    const double top = std::max(0.01, 0.2 - std::tan(M_PI / 6) * std::abs(x - 0.45));
    for (double z = top - 0.005; z > 0; z -= 0.01) csv << x << "," << z << ",0.01\n";
  }
  csv.close();
  const Result json =
      Run("analyze " + (dir_ / "heap.csv").string() + " --x-range 0,0.9 --repose-angle --json");
  ASSERT_EQ(json.code, 0) << json.err;
  google::protobuf::Struct j;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &j).ok()) << json.out;
  // the CSV's 6 significant digits
  EXPECT_NEAR(j.fields().at("angle_deg").number_value(), 30.0, 1e-3);
  EXPECT_NEAR(j.fields().at("left").struct_value().fields().at("angle_deg").number_value(), 30.0,
              1e-3);
  const Result text =
      Run("analyze " + (dir_ / "heap.csv").string() + " --x-range 0,0.9 --repose-angle");
  EXPECT_NE(text.out.find("angle of repose 30.00"), std::string::npos) << text.out;
  const Result flat =
      Run("analyze " + (dir_ / "bed.csv").string() + " --x-range 0,0.9 --repose-angle");
  EXPECT_EQ(flat.code, 1);
  EXPECT_NE(flat.err.find("no flank"), std::string::npos) << flat.err;
}

TEST_F(SegfillCli, AnalyzeTable) {
  const Result r = Run("analyze " + (dir_ / "bed.csv").string() +
                       " --x-range 0,0.9 --classes-mm 0,4,8,12 --ranges 1-9");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("80 analysed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("19.75"), std::string::npos) << r.out;  // I_seg of Dp1
  EXPECT_NE(r.out.find("Dp3"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("Dp4"), std::string::npos) << r.out;
}

TEST_F(SegfillCli, ExitCodes) {
  EXPECT_EQ(Run("--help").code, 0);
  EXPECT_EQ(Run("").code, 2);
  EXPECT_EQ(Run("no-such-command").code, 2);
  const Result help = Run("analyze --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--x-range"), std::string::npos);
  EXPECT_EQ(Run("report --help").code, 0);
  const Result no_range = Run("analyze " + (dir_ / "bed.csv").string());
  EXPECT_EQ(no_range.code, 2);
  EXPECT_NE(no_range.err.find("--x-range"), std::string::npos) << no_range.err;
  EXPECT_EQ(Run("analyze " + (dir_ / "bed.csv").string() + " --x-range 0,0.9 --bogus").code, 2);
  EXPECT_EQ(Run("analyze " + (dir_ / "bed.csv").string() + " --x-range 0,0.9 --ranges 0-12").code,
            2);
  EXPECT_EQ(Run("analyze " + (dir_ / "missing.csv").string() + " --x-range 0,0.9").code, 1);
}

TEST_F(SegfillCli, ReportFromResultDirAndCsv) {
  // a result directory as the runner writes it
  const fs::path run = dir_ / "run1";
  fs::create_directories(run);
  std::vector<segfill::analysis::BedParticle> bed;
  for (int x = 0; x < 9; ++x) {
    for (int k = 0; k <= x; ++k) bed.push_back({0.05 + 0.1 * x, 0.01 * k, 0.018});
    for (int k = 0; k < 9 - x; ++k) bed.push_back({0.05 + 0.1 * x, 0.01 * k, 0.002});
  }
  const auto seg = segfill::analysis::Analyze(bed, segfill::analysis::DefaultSettings(0, 0.9, 0));
  std::string seg_json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(seg, &seg_json, options).ok());
  std::ofstream(run / "summary.json")
      << "{\"summary\": {\"particles\": \"90\"}, \"segregation\": " << seg_json << "}";
  std::ofstream(run / "scene.json") << "{\"name\": \"glass beads\"}";
  const fs::path out = dir_ / "report";
  const Result r = Run("report " + run.string() + " " + (dir_ / "bed.csv").string() +
                       " --x-range 0,0.9 --label glass --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string html = ReadWholeFile(out / "index.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find(">glass<"), std::string::npos);  // the label given
  EXPECT_NE(html.find(">bed<"), std::string::npos);    // the CSV's default label
  for (const char* f : {"fig3_counts_1.svg", "fig3_counts_2.svg", "fig4_concentration.svg",
                        "fig5_segregation_index.svg", "fig6_log_ratio_1_2.svg",
                        "fig6_log_ratio_4_5.svg", "fig8_percolation.svg"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
    EXPECT_EQ(ReadWholeFile(out / f).rfind("<svg", 0), 0u) << f;
  }
  // the scene's name labels a result directory when no --label is given
  EXPECT_EQ(Run("report " + run.string() + " --out " + out.string()).code, 0);
  EXPECT_NE(ReadWholeFile(out / "index.html").find(">glass beads<"), std::string::npos);
  // two inputs under one label are one material of two runs, its I_seg "mean ± sd"
  const fs::path run2 = dir_ / "run2";
  fs::copy(run, run2);
  const fs::path merged_out = dir_ / "merged";
  EXPECT_EQ(Run("report " + run.string() + " " + run2.string() +
                " --label glass --label glass --out " + merged_out.string())
                .code,
            0);
  const std::string merged = ReadWholeFile(merged_out / "index.html");
  EXPECT_NE(merged.find("<td>glass</td><td>2</td>"), std::string::npos);
  EXPECT_NE(merged.find("±"), std::string::npos);
  EXPECT_NE(ReadWholeFile(merged_out / "fig5_segregation_index.svg").find("glass (2 runs)"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(merged_out / "fig3_counts_2.svg"));         // one material, one count map
  EXPECT_EQ(merged.find("Warnings of the runs"), std::string::npos);  // the runs warned of nothing
  // a run's own warnings reach the page and stderr, under its material and source
  std::ofstream(run2 / "summary.json")
      << "{\"summary\": {\"particles\": \"90\", \"warnings\": [\"398 particles in the chute\"]},"
      << " \"segregation\": " << seg_json << "}";
  const Result warned = Run("report " + run.string() + " " + run2.string() +
                            " --label glass --label glass --out " + merged_out.string());
  ASSERT_EQ(warned.code, 0) << warned.err;
  const std::string line = "glass — " + run2.string() + ": 398 particles in the chute";
  EXPECT_NE(ReadWholeFile(merged_out / "index.html").find("<li>" + line + "</li>"),
            std::string::npos);
  EXPECT_NE(warned.err.find("warning: glass: " + run2.string() + ": 398 particles in the chute"),
            std::string::npos)
      << warned.err;
  // --group-by groups a daemon's jobs, not files
  EXPECT_EQ(Run("report " + run.string() + " --group-by numerics.seed").code, 2);
  // too many labels, and a CSV without --x-range, are usage errors
  EXPECT_EQ(Run("report " + run.string() + " --label a --label b").code, 2);
  EXPECT_EQ(Run("report " + (dir_ / "bed.csv").string()).code, 2);
  EXPECT_EQ(Run("report " + (dir_ / "nothing").string() + " --x-range 0,1").code, 1);
}

}  // namespace
