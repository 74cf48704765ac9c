// server/artifacts.h: which paths a client may ask for, what kind a file is,
// and keeping a run's files as one whole folder.
#include "server/artifacts.h"

#include <gtest/gtest.h>

#include <fstream>

#include "server/sha256.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

TEST(Artifacts, OnlyPlainRelativePathsAreAsked) {
  for (const char* ok : {"bed.csv", "snapshots/snapshot_0001.vtp", "a/b/c.svg"})
    EXPECT_TRUE(IsSafeArtifactPath(ok)) << ok;
  for (const char* bad :
       {"", "/etc/passwd", "../segfill.db", "snapshots/../../x", "a//b", "./bed.csv", "a/", "a\\b"})
    EXPECT_FALSE(IsSafeArtifactPath(bad)) << bad;
  EXPECT_FALSE(IsSafeArtifactPath(std::string("bed.csv\0x", 9)));
}

TEST(Artifacts, KindsFromNames) {
  const std::pair<const char*, const char*> cases[] = {{"bed.csv", "bed"},
                                                       {"summary.json", "summary"},
                                                       {"scene.json", "scene"},
                                                       {"bed.vtp", "vtk"},
                                                       {"geometry.vtp", "geometry"},
                                                       {"snapshots/geometry.vtp", "geometry"},
                                                       {"snapshots/snapshot_0002.vtp", "snapshot"},
                                                       {"snapshots/snapshots.pvd", "collection"},
                                                       {"bed.pvd", "collection"},
                                                       {"traces.csv", "trace"},
                                                       {"fig5.svg", "figure"},
                                                       {"run.log", "log"}};
  for (const auto& [path, kind] : cases) {
    v1::Artifact a;
    ClassifyArtifact(path, &a);
    EXPECT_EQ(a.kind(), kind) << path;
    EXPECT_EQ(a.path(), path);
    EXPECT_FALSE(a.content_type().empty());
  }
}

TEST(Artifacts, KeepRunFilesMovesAWholeFolder) {
  const fs::path root = fs::path(::testing::TempDir()) / "keep-run-files";
  fs::remove_all(root);
  const fs::path from = root / "out";
  fs::create_directories(from / "snapshots");
  std::ofstream(from / "bed.csv") << "x,y,z,d\n0,0,0,0.004\n";
  std::ofstream(from / "snapshots" / "snapshot_0000.vtp") << "<VTKFile/>";
  const fs::path dest = root / "results" / "job-7";
  fs::create_directories(dest);
  std::ofstream(dest / "stale.txt") << "from an earlier attempt";
  std::vector<v1::Artifact> artifacts;
  ASSERT_TRUE(KeepRunFiles(from, dest, &artifacts).ok());
  ASSERT_EQ(artifacts.size(), 2u);
  EXPECT_EQ(artifacts[0].path(), "bed.csv");
  EXPECT_EQ(artifacts[1].path(), "snapshots/snapshot_0000.vtp");
  EXPECT_EQ(artifacts[0].size_bytes(), static_cast<int64_t>(fs::file_size(dest / "bed.csv")));
  EXPECT_EQ(artifacts[0].sha256(), Sha256FileHex(dest / "bed.csv").value_or(""));
  EXPECT_FALSE(fs::exists(dest / "stale.txt")) << "the folder is replaced, not merged";
  EXPECT_FALSE(fs::exists(root / "results" / "job-7.tmp"));
  EXPECT_EQ(ArtifactDir(root, 7), root / "results" / "job-7");
}

}  // namespace
}  // namespace segfill::server
