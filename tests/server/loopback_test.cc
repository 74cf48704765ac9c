// IsLoopbackAddress decides by the addresses a listen host resolves to, not
// by how its name starts.
#include <gtest/gtest.h>

#include "server/auth.h"

namespace segfill::server {
namespace {

TEST(Loopback, NumericAndLocalhost) {
  EXPECT_TRUE(IsLoopbackAddress("127.0.0.1:1"));
  EXPECT_TRUE(IsLoopbackAddress("127.5.6.7:1"));
  EXPECT_TRUE(IsLoopbackAddress("[::1]:1"));
  EXPECT_TRUE(IsLoopbackAddress("[::ffff:127.0.0.1]:1"));
  EXPECT_TRUE(IsLoopbackAddress("localhost:1"));  // through /etc/hosts
  EXPECT_TRUE(IsLoopbackAddress("ipv4:127.0.0.1:1"));
  EXPECT_TRUE(IsLoopbackAddress("ipv6:[::1]:1"));
  EXPECT_TRUE(IsLoopbackAddress("dns:///localhost:1"));
  EXPECT_TRUE(IsLoopbackAddress("unix:/run/segfill.sock"));
  EXPECT_TRUE(IsLoopbackAddress("unix-abstract:segfill"));
}

TEST(Loopback, NamesThatOnlyLookNumericAreNot) {
  // a DNS name, whatever its first labels: not loopback unless it resolves so
  EXPECT_FALSE(IsLoopbackAddress("127.0.0.1.example:1"));
  EXPECT_FALSE(IsLoopbackAddress("127.0.0.1.example"));
  EXPECT_FALSE(IsLoopbackAddress("localhost.example.org:1"));
}

TEST(Loopback, OtherAddressesAreNot) {
  EXPECT_FALSE(IsLoopbackAddress("0.0.0.0:1"));
  EXPECT_FALSE(IsLoopbackAddress("[::]:1"));
  EXPECT_FALSE(IsLoopbackAddress("[::ffff:10.0.0.1]:1"));
  EXPECT_FALSE(IsLoopbackAddress("10.0.0.1:1"));
  EXPECT_FALSE(IsLoopbackAddress("128.0.0.1:1"));
  EXPECT_FALSE(IsLoopbackAddress("example.org:1"));
  EXPECT_FALSE(IsLoopbackAddress(":1"));
  EXPECT_FALSE(IsLoopbackAddress("[::1:1"));
  EXPECT_FALSE(IsLoopbackAddress(""));
}

}  // namespace
}  // namespace segfill::server
