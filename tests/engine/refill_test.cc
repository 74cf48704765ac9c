#include "refill.h"

#include <gtest/gtest.h>

#include <vector>

namespace segfill {
namespace {

TEST(ResizeForRefill, GrowsToTheSizePlusItsSlackAndNoFurther) {
  std::vector<int> v;
  ResizeForRefill(&v, 3200);
  EXPECT_EQ(v.size(), 3200u);
  EXPECT_EQ(v.capacity(), 3200u + 3200u / kRefillSlackDivisor);  // not doubled
}

TEST(ResizeForRefill, KeepsItsStorageWhileTheSizeFitsIt) {
  std::vector<int> v;
  ResizeForRefill(&v, 3200);
  const int* storage = v.data();
  ResizeForRefill(&v, 10);                                 // a smaller refill
  ResizeForRefill(&v, 3200 + 3200 / kRefillSlackDivisor);  // back up to the capacity
  EXPECT_EQ(v.data(), storage);
  ResizeForRefill(&v, v.capacity() + 1);  // past it: regrown, with slack again
  EXPECT_EQ(v.capacity(), v.size() + v.size() / kRefillSlackDivisor);
}

TEST(AssignForRefill, SetsEveryElementOfTheReusedStorage) {
  std::vector<int> v(100, 7);
  AssignForRefill(&v, 80, 0);
  ASSERT_EQ(v.size(), 80u);
  for (const int x : v) EXPECT_EQ(x, 0);
}

}  // namespace
}  // namespace segfill
