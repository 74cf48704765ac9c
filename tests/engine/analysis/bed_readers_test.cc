// Both input formats of `segfill analyze`: CSV with a header, LAMMPS dump.
#include "analysis/bed_readers.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace segfill::analysis {
namespace {

TEST(BedCsv, ReadsXZDAndIgnoresOtherColumns) {
  const char* text =
      "# settled bed\n"
      "id,x,y,z,vx,vy,vz,wx,wy,wz,d,material\n"
      "0,0.1,0.05,0.2,0,0,0,0,0,0,0.004,glass\n"
      "\n"
      "1, 0.3 ,0.05, 0.01 ,0,0,0,0,0,0,2e-3,glass\r\n";
  std::vector<BedParticle> bed;
  std::string error;
  ASSERT_TRUE(ParseBedCsv(text, &bed, &error)) << error;
  ASSERT_EQ(bed.size(), 2u);
  EXPECT_DOUBLE_EQ(bed[0].x, 0.1);
  EXPECT_DOUBLE_EQ(bed[0].z, 0.2);
  EXPECT_DOUBLE_EQ(bed[0].d, 0.004);
  EXPECT_DOUBLE_EQ(bed[1].x, 0.3);
  EXPECT_DOUBLE_EQ(bed[1].z, 0.01);
  EXPECT_DOUBLE_EQ(bed[1].d, 0.002);
}

TEST(BedCsv, RadiusColumnIsDoubled) {
  std::vector<BedParticle> bed;
  std::string error;
  ASSERT_TRUE(ParseBedCsv("z,radius,x\n0.5,0.001,0.25\n", &bed, &error)) << error;
  ASSERT_EQ(bed.size(), 1u);
  EXPECT_DOUBLE_EQ(bed[0].d, 0.002);
  EXPECT_DOUBLE_EQ(bed[0].x, 0.25);
}

TEST(BedCsv, ErrorsNameTheLine) {
  std::vector<BedParticle> bed;
  std::string error;
  EXPECT_FALSE(ParseBedCsv("x,y,d\n1,2,3\n", &bed, &error));
  EXPECT_NE(error.find("line 1"), std::string::npos) << error;
  EXPECT_FALSE(ParseBedCsv("x,z,d\n1,2,3\n1,abc,3\n", &bed, &error));
  EXPECT_NE(error.find("line 3"), std::string::npos) << error;
  EXPECT_FALSE(ParseBedCsv("x,z,d\n1,2\n", &bed, &error));
  EXPECT_NE(error.find("line 2"), std::string::npos) << error;
  EXPECT_FALSE(ParseBedCsv("", &bed, &error));
}

constexpr const char* kDump =
    "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\n"
    "ITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\n"
    "ITEM: ATOMS id type x y z radius\n1 1 9 9 9 0.5\n"
    "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n2\n"
    "ITEM: BOX BOUNDS pp pp ff\n0.0 0.75\n0 0.1\n0 0.5\n"
    "ITEM: ATOMS id type x y z vx vy vz radius\n"
    "1 1 0.1 0.05 0.2 0 0 0 0.002\n"
    "2 1 0.6 0.05 0.01 0 0 0 0.0075\n";

TEST(BedDump, ReadsTheLastSnapshotWithRadius) {
  std::vector<BedParticle> bed;
  std::string error;
  ASSERT_TRUE(ParseLammpsDump(kDump, &bed, &error)) << error;
  ASSERT_EQ(bed.size(), 2u);
  EXPECT_DOUBLE_EQ(bed[0].x, 0.1);
  EXPECT_DOUBLE_EQ(bed[0].z, 0.2);
  EXPECT_DOUBLE_EQ(bed[0].d, 0.004);
  EXPECT_DOUBLE_EQ(bed[1].d, 0.015);
}

TEST(BedDump, ScaledCoordinatesAndDiameter) {
  const char* text =
      "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n1\n"
      "ITEM: BOX BOUNDS ff ff ff\n-0.5 0.5\n0 0.1\n0.1 0.3\n"
      "ITEM: ATOMS id xs ys zs diameter\n7 0.25 0.5 0.5 0.01\n";
  std::vector<BedParticle> bed;
  std::string error;
  ASSERT_TRUE(ParseLammpsDump(text, &bed, &error)) << error;
  ASSERT_EQ(bed.size(), 1u);
  EXPECT_DOUBLE_EQ(bed[0].x, -0.25);
  EXPECT_DOUBLE_EQ(bed[0].z, 0.2);
  EXPECT_DOUBLE_EQ(bed[0].d, 0.01);
}

TEST(BedDump, MissingColumnsAndShortBlocksFail) {
  std::vector<BedParticle> bed;
  std::string error;
  EXPECT_FALSE(ParseLammpsDump("ITEM: ATOMS id x y z\n1 0 0 0\n", &bed, &error));
  EXPECT_NE(error.find("radius or diameter"), std::string::npos) << error;
  EXPECT_FALSE(ParseLammpsDump("ITEM: NUMBER OF ATOMS\n3\nITEM: ATOMS id x z radius\n1 0 0 0.001\n",
                               &bed, &error));
  EXPECT_NE(error.find("1 of 3"), std::string::npos) << error;
  EXPECT_FALSE(ParseLammpsDump("ITEM: TIMESTEP\n0\n", &bed, &error));
}

TEST(BedFile, TellsTheFormatsApartByContent) {
  const auto dir = std::filesystem::temp_directory_path() / "segfill_bed_readers_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bed.txt") << "x,z,d\n0.1,0.2,0.003\n";
  std::ofstream(dir / "bed.csv") << "\n" << kDump;  // a dump, whatever the name says
  std::vector<BedParticle> csv;
  std::vector<BedParticle> dump;
  std::string error;
  ASSERT_TRUE(ReadBedFile(dir / "bed.txt", &csv, &error)) << error;
  ASSERT_TRUE(ReadBedFile(dir / "bed.csv", &dump, &error)) << error;
  EXPECT_EQ(csv.size(), 1u);
  EXPECT_EQ(dump.size(), 2u);
  EXPECT_FALSE(ReadBedFile(dir / "missing.csv", &csv, &error));
  EXPECT_NE(error.find("missing.csv"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace segfill::analysis
