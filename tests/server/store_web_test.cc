// The web page's jobs table in the store (store_web.cc): filters, sort by
// any column, offset pages with the matching total, labels and facets.
#include <gtest/gtest.h>

#include <filesystem>

#include "server/sha256.h"
#include "server/store.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

fs::path TempDb() {
  const fs::path dir =
      fs::temp_directory_path() / ("segfill-store-web-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path db = dir / "web.db";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
  return db;
}

NewJob Job(int k, const std::string& owner, const std::string& material) {
  NewJob j;
  j.scene.set_name("scene " + std::to_string(k));
  j.scene.mutable_chute()->set_material(material);
  j.canonical_scene_json = "{\"name\":\"scene " + std::to_string(k) + "\"}";
  j.scene_sha256 = Sha256Hex(j.canonical_scene_json);
  j.engine_version = "test";
  j.cache_key = Sha256Hex(j.canonical_scene_json + "\ntest");
  j.name = "job " + std::string(1, static_cast<char>('a' + (k * 7) % 26));
  j.owner = owner;
  j.labels["study"] = k % 3 == 0 ? "three" : "other";
  return j;
}

std::vector<int64_t> Ids(const std::vector<WebJobRow>& rows) {
  std::vector<int64_t> ids;
  for (const auto& r : rows) ids.push_back(r.id);
  return ids;
}

class StoreWebTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(Store::Open(TempDb(), &store_).ok());
    std::vector<NewJob> jobs;
    for (int k = 1; k <= 30; ++k)
      jobs.push_back(Job(k, k % 2 ? "ann" : "bob", k <= 10 ? "glass" : "sand"));
    std::vector<SubmitOutcome> out;
    ASSERT_TRUE(store_->Submit(jobs, &out).ok());
  }
  std::vector<WebJobRow> Browse(const WebJobQuery& q, int64_t* total) {
    std::vector<WebJobRow> rows;
    EXPECT_TRUE(store_->BrowseJobs(q, &rows, total).ok());
    return rows;
  }
  std::unique_ptr<Store> store_;
};

TEST_F(StoreWebTest, PagesNewestFirstWithTheTotal) {
  WebJobQuery q;
  q.page_size = 10;
  int64_t total = 0;
  auto rows = Browse(q, &total);
  EXPECT_EQ(total, 30);
  ASSERT_EQ(rows.size(), 10u);
  EXPECT_EQ(rows.front().id, 30);
  EXPECT_EQ(rows.front().state, "queued");
  EXPECT_EQ(rows.front().material, "sand");
  EXPECT_EQ(rows.front().labels.at("study"), "three");
  q.page = 2;
  rows = Browse(q, &total);
  EXPECT_EQ(Ids(rows).front(), 10);
  EXPECT_EQ(Ids(rows).back(), 1);
  q.page = 3;
  EXPECT_TRUE(Browse(q, &total).empty());
  EXPECT_EQ(total, 30);
}

TEST_F(StoreWebTest, FiltersCombine) {
  WebJobQuery q;
  q.owner = "ann";
  q.material = "glass";
  q.labels["study"] = "three";
  int64_t total = 0;
  EXPECT_EQ(Ids(Browse(q, &total)), (std::vector<int64_t>{9, 3}));
  EXPECT_EQ(total, 2);
  q = {};
  q.labels["study"] = "";  // the key, any value
  Browse(q, &total);
  EXPECT_EQ(total, 30);
  q.states = {"running", "failed"};
  EXPECT_TRUE(Browse(q, &total).empty());
  EXPECT_EQ(total, 0);
}

TEST_F(StoreWebTest, SortsByAnyColumnThenId) {
  WebJobQuery q;
  q.sort = "name";
  q.descending = false;
  q.page_size = 100;
  int64_t total = 0;
  const auto rows = Browse(q, &total);
  for (size_t k = 1; k < rows.size(); ++k) {
    EXPECT_TRUE(rows[k - 1].name < rows[k].name ||
                (rows[k - 1].name == rows[k].name && rows[k - 1].id < rows[k].id));
  }
  for (const char* column : {"id", "state", "progress", "material", "particles", "accuracy",
                             "owner", "labels", "estimate", "actual", "submitted", "bogus"}) {
    q.sort = column;
    EXPECT_EQ(Browse(q, &total).size(), 30u) << column;
  }
  q.sort = "material";
  q.descending = true;
  EXPECT_EQ(Browse(q, &total).front().material, "sand");
}

TEST_F(StoreWebTest, FacetsListOwnersMaterialsAndLabelKeys) {
  WebFacets f;
  ASSERT_TRUE(store_->BrowseFacets(&f).ok());
  EXPECT_EQ(f.owners, (std::vector<std::string>{"ann", "bob"}));
  EXPECT_EQ(f.materials, (std::vector<std::string>{"glass", "sand"}));
  EXPECT_EQ(f.label_keys, (std::vector<std::string>{"study"}));
}

}  // namespace
}  // namespace segfill::server
