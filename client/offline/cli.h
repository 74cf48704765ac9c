// What every `segfill` and `segfilld` subcommand shares: its signature, the
// exit codes and the option parser (CLI11 over a declarative CommandSpec)
// that also writes the --help text.
#pragma once

#include <map>
#include <ostream>
#include <span>
#include <string>
#include <vector>

namespace segfill::cli {

// Exit codes of every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;    // runtime or server error
inline constexpr int kExitUsage = 2;      // bad command line
inline constexpr int kExitJobFailed = 3;  // a job ended as failed

// A subcommand: arguments after its name; writes results to out, messages to err.
using CommandFn = int (*)(std::span<const std::string> args, std::ostream& out, std::ostream& err);

struct OptionSpec {
  std::string name;        // without the leading "--"
  std::string value_name;  // empty for a flag that takes no value
  std::string help;
  bool repeated = false;
};

struct CommandSpec {
  std::string name;      // e.g. "analyze"
  std::string synopsis;  // e.g. "PARTICLES --x-range X0,X1 [options]"
  std::string description;
  std::vector<OptionSpec> options;  // --help is added by the parser
  int min_positional = 0;
  int max_positional = 0;  // -1 = any number
};

struct ParsedArgs {
  std::map<std::string, std::vector<std::string>> values;  // flags hold one ""
  std::vector<std::string> positional;
  bool help = false;

  bool Has(const std::string& name) const { return values.contains(name); }
  // the last value given, or fallback
  std::string Get(const std::string& name, const std::string& fallback = "") const;
};

// Parses "--name value", "--name=value", flags and positionals ("--" ends
// options) with CLI11. False with *error set on an unknown option (with the
// nearest known name), a missing value, a value given to a flag, a repeated
// single option or a wrong number of positionals; --help (or -h) before "--"
// always parses (help = true).
bool ParseArgs(std::span<const std::string> args, const CommandSpec& spec, ParsedArgs* parsed,
               std::string* error);

// "usage: PROGRAM NAME SYNOPSIS", the description and one line per option.
std::string Usage(const CommandSpec& spec, const std::string& program = "segfill");

// Parses args for spec; on --help prints the usage to out and sets *exit to
// kExitOk, on a usage error prints the message and usage to err and sets
// *exit to kExitUsage. Returns whether the command should go on.
bool ParseOrExit(std::span<const std::string> args, const CommandSpec& spec, std::ostream& out,
                 std::ostream& err, ParsedArgs* parsed, int* exit,
                 const std::string& program = "segfill");

// "0,4.5,8" -> {0, 4.5, 8}; false on anything that is not a number list.
bool ParseDoubleList(const std::string& text, std::vector<double>* out);
// "1-7,7-9" -> {{1,7},{7,9}}; "1,5" -> {{1,1},{5,5}} when allow_single.
bool ParseIntPairs(const std::string& text, bool allow_single,
                   std::vector<std::pair<int, int>>* out);
// a whole-string integer
bool ParseInt(const std::string& text, int* out);

// The candidate nearest to name by edit distance, or "" when none is close
// (more than a third of the name's letters, at least 2, would change).
std::string NearestName(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace segfill::cli
