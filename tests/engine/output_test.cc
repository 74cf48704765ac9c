#include "output.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <sstream>

#include "test_scenes.h"
#include "vtk_xml.h"

namespace segfill {
namespace {

using testing::ArrayValues;
using testing::ParseXml;
using testing::ParseXmlFile;
using testing::XmlElement;

// The values of the DataArray named name in doc, decoded; fails the test
// when it is missing, not binary, or does not decode.
template <typename T>
std::vector<T> Values(const XmlElement& doc, const std::string& name) {
  const XmlElement* array = doc.DataArray(name);
  EXPECT_NE(array, nullptr) << name;
  if (!array) return {};
  EXPECT_EQ(array->Attribute("format"), "binary") << name;
  std::string error;
  std::vector<T> values = ArrayValues<T>(*array, &error);
  EXPECT_EQ(error, "");
  return values;
}

// Bit for bit: NaN-safe and -0.0 != 0.0.
template <typename T>
bool SameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

TEST(Output, VtpHoldsEveryPointArrayInBinaryBitForBit) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 1.0 / 3.0, 0.0, 0.0, 0.003);
  testing::AddParticle(&scene, 0.1, 0.0, 0.0, 0.009)->mutable_velocity()->set_z(-2.0);
  testing::AddParticle(&scene, 0.2, 1e-17, -0.25, 0.020)->mutable_angular_velocity()->set_y(3.0);
  testing::Simulation sim(testing::CompileOrDie(scene));
  sim.Run(17);  // positions off any round number
  const State& s = sim.state;
  const std::string xml = StateVtp(sim.model, s, {0.0, 0.004, 0.008, 0.012, 0.016, 0.020});
  std::string error;
  const auto doc = ParseXml(xml, &error);
  ASSERT_NE(doc, nullptr) << error;
  EXPECT_EQ(doc->name, "VTKFile");
  EXPECT_EQ(doc->Attribute("type"), "PolyData");
  EXPECT_EQ(doc->Attribute("byte_order"), "LittleEndian");
  EXPECT_EQ(doc->Attribute("header_type"), "UInt64");
  for (const XmlElement* array : doc->Find("DataArray"))
    EXPECT_EQ(array->Attribute("format"), "binary") << array->Attribute("Name");
  const auto pieces = doc->Find("Piece");
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_EQ(pieces[0]->Attribute("NumberOfPoints"), "3");
  EXPECT_EQ(pieces[0]->Attribute("NumberOfVerts"), "3");

  const auto points = Values<double>(*doc, "points");
  ASSERT_EQ(points.size(), 9u);
  for (size_t i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(SameBits(points[3 * i + k], s.x[i][k])) << i << k;
  const auto diameter = Values<double>(*doc, "diameter");
  const auto radius = Values<double>(*doc, "radius");
  ASSERT_EQ(diameter.size(), 3u);
  ASSERT_EQ(radius.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(SameBits(diameter[i], 2.0 * s.radius[i])) << i;
    EXPECT_TRUE(SameBits(radius[i], s.radius[i])) << i;
  }
  EXPECT_EQ(diameter, (std::vector<double>{0.003, 0.009, 0.020}));
  EXPECT_EQ(Values<int32_t>(*doc, "size_class"), (std::vector<int32_t>{1, 3, 5}));  // 20 mm: Dp5
  EXPECT_EQ(Values<int64_t>(*doc, "id"), s.id);
  EXPECT_EQ(Values<int32_t>(*doc, "material"), s.material);
  const auto velocity = Values<double>(*doc, "velocity");
  ASSERT_EQ(velocity.size(), 9u);
  EXPECT_EQ(velocity[5], -2.0);
  EXPECT_EQ(Values<double>(*doc, "angular_velocity")[7], 3.0);

  // one vertex cell per particle: ParaView shows the points as loaded
  const auto verts = doc->Find("Verts");
  ASSERT_EQ(verts.size(), 1u);
  EXPECT_EQ(Values<int64_t>(*verts[0], "connectivity"), (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(Values<int64_t>(*verts[0], "offsets"), (std::vector<int64_t>{1, 2, 3}));
}

TEST(Output, AnEmptyStateIsAValidVtp) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.0, 0.003);
  std::string error;
  const auto doc = ParseXml(StateVtp(testing::CompileOrDie(scene), State(), {}), &error);
  ASSERT_NE(doc, nullptr) << error;
  EXPECT_TRUE(Values<double>(*doc, "points").empty());
  EXPECT_TRUE(Values<int64_t>(*doc, "offsets").empty());
}

TEST(Output, GeometryHasTheContainersFacesAndTheChutesSides) {
  const Model model = testing::CompileOrDie(testing::TinyFilling());
  std::string error;
  const auto doc = ParseXml(GeometryVtp(model), &error);
  ASSERT_NE(doc, nullptr) << error;
  const auto pieces = doc->Find("Piece");
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_EQ(pieces[0]->Attribute("NumberOfPolys"), "9");  // 5 open-top box faces, 4 chute sides
  EXPECT_EQ(pieces[0]->Attribute("NumberOfPoints"), "36");
  EXPECT_EQ(Values<int32_t>(*doc, "object"), (std::vector<int32_t>{0, 0, 0, 0, 0, 1, 1, 1, 1}));
  const int acryl = 1;
  EXPECT_EQ(Values<int32_t>(*doc, "material")[0], acryl);
  const auto offsets = Values<int64_t>(*doc, "offsets");
  ASSERT_EQ(offsets.size(), 9u);
  EXPECT_EQ(offsets.back(), 36);
  // container 0.12 x 0.02 x 0.08 m; chute 0.02 m wide from its exit (0.08 m) up 0.10 m
  const auto points = Values<double>(*doc, "points");
  ASSERT_EQ(points.size(), 3u * 36u);
  for (size_t i = 0; i < 36; ++i) {
    const double x = points[3 * i], y = points[3 * i + 1], z = points[3 * i + 2];
    if (i < 20) {
      EXPECT_TRUE(x == 0.0 || x == 0.12) << i;
      EXPECT_TRUE(z == 0.0 || z == 0.08) << i;
    } else {
      EXPECT_TRUE(x == 0.0 || x == 0.02) << i;
      EXPECT_TRUE(z == 0.08 || std::abs(z - 0.18) < 1e-15) << i;
    }
    EXPECT_TRUE(y == 0.0 || y == 0.02) << i;
  }
}

TEST(Output, APlaneWallIsASquareInItsPlaneAcrossTheScene) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.5, 0.01);
  auto* plane = scene.add_walls();
  plane->set_material("wall");
  plane->mutable_plane()->mutable_point()->set_z(-0.1);
  plane->mutable_plane()->mutable_normal()->set_y(1.0);
  plane->mutable_plane()->mutable_normal()->set_z(1.0);
  const Model model = testing::CompileOrDie(scene);
  std::string error;
  const auto doc = ParseXml(GeometryVtp(model), &error);
  ASSERT_NE(doc, nullptr) << error;
  EXPECT_EQ(Values<int32_t>(*doc, "object"), (std::vector<int32_t>{2}));
  const auto p = Values<double>(*doc, "points");
  ASSERT_EQ(p.size(), 12u);
  const Vec3 n = Vec3(0, 1, 1).normalized();
  for (size_t i = 0; i < 4; ++i) {
    const Vec3 corner(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    EXPECT_NEAR(n.dot(corner - Vec3(0, 0, -0.1)), 0.0, 1e-12) << i;
    EXPECT_GT((corner - Vec3(0, 0, -0.1)).norm(), 0.5) << "spans the particle's height";
  }
}

TEST(Output, BedPvdPairsTheBedWithTheGeometry) {
  const std::string pvd = PvdCollection({{0.5, {"bed.vtp", "geometry.vtp"}}});
  std::string error;
  const auto doc = ParseXml(pvd, &error);
  ASSERT_NE(doc, nullptr) << error;
  EXPECT_EQ(doc->Attribute("type"), "Collection");
  const auto sets = doc->Find("DataSet");
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0]->Attribute("part"), "0");
  EXPECT_EQ(sets[0]->Attribute("file"), "bed.vtp");
  EXPECT_EQ(sets[1]->Attribute("part"), "1");
  EXPECT_EQ(sets[1]->Attribute("file"), "geometry.vtp");
  EXPECT_EQ(sets[1]->Attribute("timestep"), "0.5");
}

// The (timestep, part, file) of every DataSet of the .pvd at path; fails
// the test when it is not complete XML.
std::vector<std::string> DataSets(const std::filesystem::path& path) {
  std::string error;
  const auto doc = ParseXmlFile(path, &error);
  EXPECT_NE(doc, nullptr) << path << ": " << error;
  std::vector<std::string> sets;
  if (!doc) return sets;
  EXPECT_EQ(doc->Attribute("type"), "Collection");
  for (const XmlElement* e : doc->Find("DataSet"))
    sets.push_back(e->Attribute("timestep") + " " + e->Attribute("part") + " " +
                   e->Attribute("file"));
  return sets;
}

std::string Snapshot(int i) {
  char name[32];
  std::snprintf(name, sizeof name, "snapshot_%04d.vtp", i);
  return name;
}

TEST(Output, ASeriesIsCompleteXmlAfterEveryAppendAndAfterAResume) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("segfill_pvd_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "snapshots.pvd";
  std::vector<std::string> expected;
  {
    PvdSeries series(path);
    EXPECT_EQ(series.Open(0), 0);
    EXPECT_TRUE(DataSets(path).empty());
    for (int i = 0; i < 5; ++i) {
      const double t = 0.01 * (i + 1);
      series.Append({t, {Snapshot(i), "geometry.vtp"}});
      std::ostringstream time;
      time << t;
      expected.push_back(time.str() + " 0 " + Snapshot(i));
      expected.push_back(time.str() + " 1 geometry.vtp");
      EXPECT_EQ(DataSets(path), expected) << "after " << i + 1;
    }
  }
  // resumed from a checkpoint taken after the third: the fourth and fifth
  // (written after it) are dropped, then written again
  expected.resize(6);
  PvdSeries resumed(path);
  EXPECT_EQ(resumed.Open(3), 3);
  EXPECT_EQ(DataSets(path), expected);
  resumed.Append({0.04, {Snapshot(3), "geometry.vtp"}});
  expected.push_back("0.04 0 " + Snapshot(3));
  expected.push_back("0.04 1 geometry.vtp");
  EXPECT_EQ(DataSets(path), expected);

  // asked for more than the file holds: all of it
  PvdSeries again(path);
  EXPECT_EQ(again.Open(9), 4);
  EXPECT_EQ(DataSets(path), expected);
  // no file there: a new collection
  PvdSeries fresh(dir / "none.pvd");
  EXPECT_EQ(fresh.Open(2), 0);
  EXPECT_TRUE(DataSets(dir / "none.pvd").empty());
  std::filesystem::remove_all(dir);
}

TEST(Output, BedCsvKeepsFullPrecision) {
  BedRecord p{7, 0.1, 1.0 / 3.0, 2e-17, 0, 0, 0, 0, 0, 0, 0.0123456789012345678, "sand"};
  const std::string csv = BedCsv({p});
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "id,x,y,z,vx,vy,vz,wx,wy,wz,d,material");
  std::istringstream in(csv.substr(csv.find('\n') + 1));
  std::string cell;
  std::getline(in, cell, ',');
  EXPECT_EQ(cell, "7");
  std::getline(in, cell, ',');
  std::getline(in, cell, ',');
  EXPECT_EQ(std::stod(cell), 1.0 / 3.0);
}

}  // namespace
}  // namespace segfill
