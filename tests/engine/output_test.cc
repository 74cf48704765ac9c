#include "output.h"

#include <gtest/gtest.h>

#include <regex>
#include <sstream>

#include "test_scenes.h"

namespace segfill {
namespace {

// The values between <DataArray ... Name="name" ...> and </DataArray>.
std::vector<double> ArrayValues(const std::string& xml, const std::string& name) {
  const std::regex open("<DataArray[^>]*Name=\"" + name + "\"[^>]*>");
  std::smatch m;
  EXPECT_TRUE(std::regex_search(xml, m, open)) << name;
  const size_t begin = static_cast<size_t>(m.position(0) + m.length(0));
  const size_t end = xml.find("</DataArray>", begin);
  std::istringstream in(xml.substr(begin, end - begin));
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  return values;
}

TEST(Output, VtpHoldsEveryPointArrayForParaView) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.0, 0.003);
  testing::AddParticle(&scene, 0.1, 0.0, 0.0, 0.009)->mutable_velocity()->set_z(-2.0);
  testing::AddParticle(&scene, 0.2, 0.0, 0.0, 0.020);
  testing::Simulation sim(testing::CompileOrDie(scene));
  const std::string xml = StateVtp(sim.model, sim.state, {0.0, 0.004, 0.008, 0.012, 0.016, 0.020});
  EXPECT_EQ(xml.rfind("<?xml", 0), 0u);
  EXPECT_NE(xml.find("<VTKFile type=\"PolyData\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfPoints=\"3\""), std::string::npos);
  EXPECT_EQ(ArrayValues(xml, "diameter"), (std::vector<double>{0.003, 0.009, 0.020}));
  EXPECT_EQ(ArrayValues(xml, "size_class"), (std::vector<double>{1, 3, 5}));  // 20 mm in Dp5
  EXPECT_EQ(ArrayValues(xml, "velocity").size(), 9u);
  EXPECT_EQ(ArrayValues(xml, "velocity")[5], -2.0);
  EXPECT_EQ(ArrayValues(xml, "points"), (std::vector<double>{0, 0, 0, 0.1, 0, 0, 0.2, 0, 0}));
  // every element opened is closed
  const auto count = [&](const std::string& s) {
    size_t n = 0;
    for (size_t p = xml.find(s); p != std::string::npos; p = xml.find(s, p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<DataArray"), count("</DataArray>"));
  EXPECT_EQ(count("<Piece"), count("</Piece>"));
}

TEST(Output, PvdListsTheSnapshotsInTimeOrder) {
  const std::string pvd = PvdCollection({{0.01, "snapshot_0000.vtp"}, {0.02, "snapshot_0001.vtp"}});
  EXPECT_NE(pvd.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_LT(pvd.find("timestep=\"0.01\" part=\"0\" file=\"snapshot_0000.vtp\""),
            pvd.find("timestep=\"0.02\" part=\"0\" file=\"snapshot_0001.vtp\""));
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
