// The one JSON layout of a segregation analysis and the names of its indices.
#include "analysis/json_report.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>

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

TEST(SegregationJson, Shape) {
  // class 1 in columns 1 and 2, class 2 empty; 2 x 2 sections, one range
  Settings s = DefaultSettings(0.0, 0.2, 0.0);
  s.class_edges = {0.0, 0.004, 0.008};
  s.x_sections = 2;
  s.z_sections = 2;
  s.ranges = {{1, 2}};
  const std::vector<BedParticle> bed = {{0.05, 0.0, 0.002}, {0.15, 0.1, 0.002}, {0.15, 0.0, 0.003}};
  const std::string json = SegregationJson(Analyze(bed, s));
  EXPECT_EQ(json.find('\n'), std::string::npos) << "one line: " << json;
  const Struct j = Parse(json);

  const auto& classes = Field(j, "classes").list_value();
  ASSERT_EQ(classes.values_size(), 2);
  const Struct& c1 = classes.values(0).struct_value();
  const Struct& c2 = classes.values(1).struct_value();
  EXPECT_EQ(Field(c1, "class").number_value(), 1);
  EXPECT_EQ(Field(c1, "key").string_value(), "I_seg_1");
  EXPECT_EQ(Field(c1, "count").number_value(), 3);
  EXPECT_TRUE(Field(c1, "low_count").has_bool_value());
  EXPECT_NEAR(Field(c1, "segregation_index").number_value(), 25.0, 1e-12);  // Cbar = 25, 75
  EXPECT_TRUE(Field(c2, "segregation_index").has_null_value());
  EXPECT_EQ(Field(c2, "class").number_value(), 2);
  EXPECT_DOUBLE_EQ(Field(c2, "d_high").number_value(), 0.008);

  const auto& mean1 = Field(c1, "mean_concentration").list_value();
  ASSERT_EQ(mean1.values_size(), 2);
  EXPECT_NEAR(mean1.values(1).number_value(), 75.0, 1e-12);
  const auto& mean2 = Field(c2, "mean_concentration").list_value();
  ASSERT_EQ(mean2.values_size(), 2);
  EXPECT_TRUE(mean2.values(0).has_null_value());

  // counts[x][z]
  const auto& counts = Field(c1, "counts").list_value();
  ASSERT_EQ(counts.values_size(), 2);
  ASSERT_EQ(counts.values(1).list_value().values_size(), 2);
  EXPECT_EQ(counts.values(0).list_value().values(0).number_value(), 1);
  EXPECT_EQ(counts.values(0).list_value().values(1).number_value(), 0);
  EXPECT_EQ(counts.values(1).list_value().values(0).number_value(), 1);
  EXPECT_EQ(counts.values(1).list_value().values(1).number_value(), 1);

  const auto& perc = Field(j, "percolation").list_value();
  ASSERT_EQ(perc.values_size(), 1);
  const Struct& p = perc.values(0).struct_value();
  EXPECT_EQ(Field(p, "key").string_value(), "a_1_2[1-2]");
  EXPECT_EQ(Field(p, "i").number_value(), 1);
  EXPECT_EQ(Field(p, "j").number_value(), 2);
  EXPECT_EQ(Field(p, "first").number_value(), 1);
  EXPECT_EQ(Field(p, "last").number_value(), 2);
  EXPECT_TRUE(Field(p, "a").has_null_value());
  EXPECT_EQ(Field(p, "points").number_value(), 0);
  EXPECT_EQ(Field(p, "reason").string_value(), "class 2 has no particles");

  EXPECT_DOUBLE_EQ(Field(j, "z_top").number_value(), 0.1);
  EXPECT_DOUBLE_EQ(Field(j, "z_bottom").number_value(), 0.0);
  EXPECT_EQ(Field(j, "x_sections").number_value(), 2);
  EXPECT_EQ(Field(j, "z_sections").number_value(), 2);
  EXPECT_EQ(Field(j, "normalization").string_value(), "row");
  EXPECT_EQ(Field(j, "x_max").number_value(), 0.2);
}

TEST(SegregationJson, DefinedIndexHasNullReason) {
  std::vector<BedParticle> bed;
  for (int x = 0; x < 9; ++x) {
    bed.push_back({0.05 + 0.1 * x, 0.0, 0.002});
    bed.push_back({0.05 + 0.1 * x, 0.0, 0.018});
  }
  const Struct j = Parse(SegregationJson(Analyze(bed, DefaultSettings(0.0, 0.9, 0.0))));
  const Struct& p = Field(j, "percolation").list_value().values(3).struct_value();  // (1, 5)
  EXPECT_EQ(Field(p, "j").number_value(), 5);
  EXPECT_NEAR(Field(p, "a").number_value(), 0.0, 1e-12);
  EXPECT_EQ(Field(p, "points").number_value(), 7);
  EXPECT_TRUE(Field(p, "reason").has_null_value());
}

TEST(SegregationJson, KeysAndNumbers) {
  EXPECT_EQ(SegregationKey(3), "I_seg_3");
  EXPECT_EQ(PercolationKey(1, 2, 1, 7), "a_1_2[1-7]");
  EXPECT_EQ(PercolationKey(4, 5, 3, 9), "a_4_5[3-9]");
  EXPECT_EQ(JsonNumber(0.004), "0.004");  // the shortest form that reads back
  EXPECT_EQ(JsonNumber(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(JsonNumber(std::nan("")), "null");
  EXPECT_EQ(JsonString("a\"b\n"), "\"a\\\"b\\u000a\"");
}

}  // namespace
}  // namespace segfill::analysis
