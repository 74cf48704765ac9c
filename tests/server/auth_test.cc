// Tokens file, bearer tokens, loopback detection, who may cancel what.
#include "server/auth.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

namespace segfill::server {
namespace {

std::string WriteTokens(const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("segfill-tokens-" + std::to_string(getpid()) + ".txt");
  std::ofstream(path) << text;
  return path.string();
}

TEST(Auth, LoopbackAddresses) {
  EXPECT_TRUE(IsLoopbackAddress("127.0.0.1:50051"));
  EXPECT_TRUE(IsLoopbackAddress("localhost:1"));
  EXPECT_TRUE(IsLoopbackAddress("[::1]:50051"));
  EXPECT_TRUE(IsLoopbackAddress("unix:/run/segfill.sock"));
  EXPECT_FALSE(IsLoopbackAddress("0.0.0.0:50051"));
  EXPECT_FALSE(IsLoopbackAddress("[::]:50051"));
  EXPECT_FALSE(IsLoopbackAddress("lab-server:50051"));
  EXPECT_FALSE(IsLoopbackAddress("10.1.2.3:50051"));
}

TEST(Auth, WithoutTokensEveryoneIsNamedByHint) {
  Authenticator auth;
  Caller c;
  ASSERT_TRUE(auth.Authenticate(std::nullopt, std::string("ann"), &c).ok());
  EXPECT_EQ(c.user, "ann");
  EXPECT_FALSE(c.admin);
  ASSERT_TRUE(auth.Authenticate(std::nullopt, std::nullopt, &c).ok());
  EXPECT_EQ(c.user, "local");
}

TEST(Auth, TokensFile) {
  Authenticator auth;
  ASSERT_TRUE(Authenticator::FromTokensFile(WriteTokens("# lab tokens\n"
                                                        "ann-token-0123456789 ann\n"
                                                        "root-token-0123456789 boss admin\n"),
                                            &auth)
                  .ok());
  EXPECT_TRUE(auth.requires_tokens());
  Caller c;
  ASSERT_TRUE(
      auth.Authenticate(std::string("Bearer ann-token-0123456789"), std::string("boss"), &c).ok());
  EXPECT_EQ(c.user, "ann");  // the hint does not override a token
  EXPECT_FALSE(c.admin);
  ASSERT_TRUE(
      auth.Authenticate(std::string("Bearer root-token-0123456789"), std::nullopt, &c).ok());
  EXPECT_TRUE(c.admin);
  EXPECT_EQ(auth.Authenticate(std::nullopt, std::nullopt, &c).code(), ErrorCode::kUnauthenticated);
  EXPECT_EQ(auth.Authenticate(std::string("Bearer nope-nope-nope-nope"), std::nullopt, &c).code(),
            ErrorCode::kUnauthenticated);
  EXPECT_EQ(auth.Authenticate(std::string("ann-token-0123456789"), std::nullopt, &c).code(),
            ErrorCode::kUnauthenticated);
}

TEST(Auth, BadTokensFiles) {
  Authenticator auth;
  EXPECT_FALSE(Authenticator::FromTokensFile("/nonexistent/tokens", &auth).ok());
  EXPECT_FALSE(Authenticator::FromTokensFile(WriteTokens("short ann\n"), &auth).ok());
  EXPECT_FALSE(
      Authenticator::FromTokensFile(WriteTokens("long-enough-token-1 ann king\n"), &auth).ok());
  EXPECT_FALSE(Authenticator::FromTokensFile(WriteTokens("# nothing\n"), &auth).ok());
  const Status s = Authenticator::FromTokensFile(WriteTokens("long-enough-token-1\n"), &auth);
  EXPECT_NE(s.message().find(":1:"), std::string::npos) << s.message();
}

TEST(Auth, OwnersAndAdminsModify) {
  EXPECT_TRUE(MayModify({"ann", false}, "ann"));
  EXPECT_FALSE(MayModify({"bob", false}, "ann"));
  EXPECT_TRUE(MayModify({"boss", true}, "ann"));
}

TEST(Auth, TokensFileReadableByOthersWarns) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("segfill-tokens-mode-" + std::to_string(getpid()) + ".txt");
  std::ofstream(path) << "ann-token-0123456789 ann\n";
  std::filesystem::permissions(path, std::filesystem::perms(0644));
  const std::string expected = "tokens file " + path.string() +
                               " is open to every user (mode 0644); chmod o-rwx " + path.string();
  EXPECT_EQ(TokensFileWarning(path), expected);
  Authenticator auth;
  ::testing::internal::CaptureStderr();
  EXPECT_TRUE(Authenticator::FromTokensFile(path.string(), &auth).ok());
  const std::string log = ::testing::internal::GetCapturedStderr();
  EXPECT_TRUE(std::regex_match(log, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z segfilld )"
                                               R"(warning: [^\n]*\n)")))
      << log;
  EXPECT_NE(log.find(expected), std::string::npos) << log;

  // the lab install: readable by the daemon's group, not by every user
  std::filesystem::permissions(path, std::filesystem::perms(0640));
  EXPECT_EQ(TokensFileWarning(path), "");
  std::filesystem::permissions(path, std::filesystem::perms(0604));
  EXPECT_NE(TokensFileWarning(path).find("(mode 0604)"), std::string::npos);
  std::filesystem::permissions(path, std::filesystem::perms(0600));
  EXPECT_EQ(TokensFileWarning(path), "");
  ::testing::internal::CaptureStderr();
  EXPECT_TRUE(Authenticator::FromTokensFile(path.string(), &auth).ok());
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace segfill::server
