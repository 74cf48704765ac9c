// The option parser every segfill and segfilld command shares (CLI11 under a
// CommandSpec): values, repeats, flags, positionals, "--", errors and help.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "offline/cli.h"

namespace segfill::cli {
namespace {

const CommandSpec kSpec{"list",
                        "[options] [FILE...]",
                        "A test command.",
                        {{"state", "STATE", "a state", true},
                         {"label", "KEY=VALUE", "a label", true},
                         {"name", "NAME", "a name"},
                         {"json", "", "as JSON"}},
                        0,
                        2};

bool Parse(const std::vector<std::string>& args, ParsedArgs* parsed, std::string* error) {
  return ParseArgs(args, kSpec, parsed, error);
}

TEST(ParseArgs, ValuesFlagsAndPositionals) {
  ParsedArgs p;
  std::string error;
  ASSERT_TRUE(
      Parse({"a.json", "--state", "queued", "--state=running", "--json", "--name", "n", "b.json"},
            &p, &error))
      << error;
  EXPECT_EQ(p.values["state"], (std::vector<std::string>{"queued", "running"}));
  EXPECT_TRUE(p.Has("json"));
  EXPECT_EQ(p.Get("name"), "n");
  EXPECT_EQ(p.Get("label", "none"), "none");
  EXPECT_EQ(p.positional, (std::vector<std::string>{"a.json", "b.json"}));
  EXPECT_FALSE(p.help);
}

TEST(ParseArgs, DoubleDashEndsOptions) {
  ParsedArgs p;
  std::string error;
  ASSERT_TRUE(Parse({"--json", "--", "--name"}, &p, &error)) << error;
  EXPECT_EQ(p.positional, (std::vector<std::string>{"--name"}));
  EXPECT_FALSE(p.Has("name"));
}

TEST(ParseArgs, UnknownOptionSuggestsTheNearest) {
  ParsedArgs p;
  std::string error;
  EXPECT_FALSE(Parse({"--stat", "queued"}, &p, &error));
  EXPECT_EQ(error, "unknown option --stat; did you mean --state?");
  error.clear();
  EXPECT_FALSE(Parse({"--jsn"}, &p, &error));
  EXPECT_EQ(error, "unknown option --jsn; did you mean --json?");
  error.clear();
  EXPECT_FALSE(Parse({"--zzzzzzzz"}, &p, &error));
  EXPECT_EQ(error, "unknown option --zzzzzzzz");
}

TEST(ParseArgs, MissingValue) {
  ParsedArgs p;
  std::string error;
  EXPECT_FALSE(Parse({"--name"}, &p, &error));
  EXPECT_EQ(error, "--name needs a value (NAME)");
}

TEST(ParseArgs, ValueOnAFlag) {
  ParsedArgs p;
  std::string error;
  EXPECT_FALSE(Parse({"--json=yes"}, &p, &error));
  EXPECT_EQ(error, "--json takes no value");
}

TEST(ParseArgs, RepeatedSingleOption) {
  ParsedArgs p;
  std::string error;
  EXPECT_FALSE(Parse({"--name", "a", "--name", "b"}, &p, &error));
  EXPECT_EQ(error, "--name given more than once");
  ParsedArgs q;
  EXPECT_FALSE(Parse({"--json", "--json"}, &q, &error));
  EXPECT_EQ(error, "--json given more than once");
}

TEST(ParseArgs, PositionalCount) {
  ParsedArgs p;
  std::string error;
  EXPECT_FALSE(Parse({"a", "b", "c"}, &p, &error));
  EXPECT_EQ(error, "too many arguments (c)");
  CommandSpec one = kSpec;
  one.min_positional = 1;
  ParsedArgs q;
  EXPECT_FALSE(ParseArgs(std::vector<std::string>{"--json"}, one, &q, &error));
  EXPECT_EQ(error, "missing argument");
}

TEST(ParseArgs, HelpWinsOverErrors) {
  ParsedArgs p;
  std::string error;
  ASSERT_TRUE(Parse({"--bogus", "--help"}, &p, &error));
  EXPECT_TRUE(p.help);
  ParsedArgs q;
  ASSERT_TRUE(Parse({"-h"}, &q, &error));
  EXPECT_TRUE(q.help);
}

TEST(ParseOrExit, HelpOnOutUsageErrorsOnErr) {
  std::ostringstream out, err;
  ParsedArgs p;
  int exit = -1;
  EXPECT_FALSE(ParseOrExit(std::vector<std::string>{"--help"}, kSpec, out, err, &p, &exit));
  EXPECT_EQ(exit, kExitOk);
  EXPECT_EQ(out.str().rfind("usage: segfill list [options] [FILE...]\n", 0), 0u) << out.str();
  EXPECT_NE(out.str().find("--state STATE"), std::string::npos);
  EXPECT_NE(out.str().find("(repeatable)"), std::string::npos);
  EXPECT_TRUE(err.str().empty());

  std::ostringstream out2, err2;
  ParsedArgs q;
  EXPECT_FALSE(ParseOrExit(std::vector<std::string>{"--nme", "x"}, kSpec, out2, err2, &q, &exit,
                           "segfilld"));
  EXPECT_EQ(exit, kExitUsage);
  EXPECT_TRUE(out2.str().empty());
  EXPECT_EQ(err2.str().rfind("segfilld list: unknown option --nme; did you mean --name?\n", 0), 0u)
      << err2.str();
  EXPECT_NE(err2.str().find("usage: segfilld list"), std::string::npos);
}

}  // namespace
}  // namespace segfill::cli
