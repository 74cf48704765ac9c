// The `segfill analyze --json` shape.
#include "analysis/json_report.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "analysis/segregation.h"

namespace segfill::analysis {
namespace {

using google::protobuf::Struct;
using google::protobuf::Value;

Struct Parse(const std::string& json) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &s);
  EXPECT_TRUE(status.ok()) << status.message() << "\n" << json;
  return s;
}

const Value& Field(const Struct& s, const std::string& name) {
  static const Value kMissing;
  const auto it = s.fields().find(name);
  EXPECT_NE(it, s.fields().end()) << name;
  return it == s.fields().end() ? kMissing : it->second;
}

TEST(AnalyzeJson, Shape) {
  // class 1 in columns 1 and 2, class 2 empty; 2 x 2 sections, one range
  Settings s = DefaultSettings(0.0, 0.2, 0.0);
  s.class_edges = {0.0, 0.004, 0.008};
  s.x_sections = 2;
  s.z_sections = 2;
  s.ranges = {{1, 2}};
  const std::vector<BedParticle> bed = {{0.05, 0.0, 0.002}, {0.15, 0.1, 0.002}, {0.15, 0.0, 0.003}};
  const Struct j = Parse(AnalyzeJson(Analyze(bed, s)));

  const auto& iseg = Field(j, "segregation_index").list_value();
  ASSERT_EQ(iseg.values_size(), 2);
  EXPECT_NEAR(iseg.values(0).number_value(), 25.0, 1e-12);  // Cbar = 25, 75
  EXPECT_TRUE(iseg.values(1).has_null_value());

  const auto& mean = Field(j, "mean_concentration").list_value();
  ASSERT_EQ(mean.values_size(), 2);
  ASSERT_EQ(mean.values(0).list_value().values_size(), 2);
  EXPECT_NEAR(mean.values(0).list_value().values(1).number_value(), 75.0, 1e-12);
  ASSERT_EQ(mean.values(1).list_value().values_size(), 2);
  EXPECT_TRUE(mean.values(1).list_value().values(0).has_null_value());

  // counts[class][x][z]
  const auto& counts = Field(j, "counts").list_value();
  ASSERT_EQ(counts.values_size(), 2);
  const auto& c1 = counts.values(0).list_value();
  ASSERT_EQ(c1.values_size(), 2);
  ASSERT_EQ(c1.values(1).list_value().values_size(), 2);
  EXPECT_EQ(c1.values(0).list_value().values(0).number_value(), 1);
  EXPECT_EQ(c1.values(0).list_value().values(1).number_value(), 0);
  EXPECT_EQ(c1.values(1).list_value().values(0).number_value(), 1);
  EXPECT_EQ(c1.values(1).list_value().values(1).number_value(), 1);

  const auto& perc = Field(j, "percolation").list_value();
  ASSERT_EQ(perc.values_size(), 1);
  const Struct& p = perc.values(0).struct_value();
  EXPECT_EQ(Field(p, "i").number_value(), 1);
  EXPECT_EQ(Field(p, "j").number_value(), 2);
  ASSERT_EQ(Field(p, "range").list_value().values_size(), 2);
  EXPECT_EQ(Field(p, "range").list_value().values(0).number_value(), 1);
  EXPECT_EQ(Field(p, "range").list_value().values(1).number_value(), 2);
  EXPECT_TRUE(Field(p, "a").has_null_value());
  EXPECT_EQ(Field(p, "points").number_value(), 0);
  EXPECT_EQ(Field(p, "reason").string_value(), "class 2 has no particles");

  EXPECT_DOUBLE_EQ(Field(j, "z_top").number_value(), 0.1);
  EXPECT_DOUBLE_EQ(Field(j, "z_bottom").number_value(), 0.0);
  EXPECT_EQ(Field(j, "x_sections").number_value(), 2);
  EXPECT_EQ(Field(j, "z_sections").number_value(), 2);
  EXPECT_EQ(Field(j, "normalization").string_value(), "NORMALIZATION_ROW");
  EXPECT_EQ(Field(j, "x_range").list_value().values(1).number_value(), 0.2);
  const auto& classes = Field(j, "classes").list_value();
  ASSERT_EQ(classes.values_size(), 2);
  EXPECT_EQ(Field(classes.values(0).struct_value(), "count").number_value(), 3);
  EXPECT_EQ(Field(classes.values(1).struct_value(), "i").number_value(), 2);
  EXPECT_DOUBLE_EQ(Field(classes.values(1).struct_value(), "d_high").number_value(), 0.008);
}

TEST(AnalyzeJson, DefinedIndexHasNullReason) {
  std::vector<BedParticle> bed;
  for (int x = 0; x < 9; ++x) {
    bed.push_back({0.05 + 0.1 * x, 0.0, 0.002});
    bed.push_back({0.05 + 0.1 * x, 0.0, 0.018});
  }
  const Struct j = Parse(AnalyzeJson(Analyze(bed, DefaultSettings(0.0, 0.9, 0.0))));
  const Struct& p = Field(j, "percolation").list_value().values(3).struct_value();  // (1, 5)
  EXPECT_EQ(Field(p, "j").number_value(), 5);
  EXPECT_NEAR(Field(p, "a").number_value(), 0.0, 1e-12);
  EXPECT_EQ(Field(p, "points").number_value(), 7);
  EXPECT_TRUE(Field(p, "reason").has_null_value());
}

}  // namespace
}  // namespace segfill::analysis
