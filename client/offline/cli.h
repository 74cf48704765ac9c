// What every `segfill` subcommand shares: its signature, the exit codes and
// a small option parser that also writes the --help text.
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
// options). False with *error set on an unknown option, a missing value, a
// repeated single option or a wrong number of positionals; --help always
// parses (help = true).
bool ParseArgs(std::span<const std::string> args, const CommandSpec& spec, ParsedArgs* parsed,
               std::string* error);

// "usage: segfill NAME SYNOPSIS", the description and one line per option.
std::string Usage(const CommandSpec& spec);

// Parses args for spec; on --help prints the usage to out and sets *exit to
// kExitOk, on a usage error prints the message and usage to err and sets
// *exit to kExitUsage. Returns whether the command should go on.
bool ParseOrExit(std::span<const std::string> args, const CommandSpec& spec, std::ostream& out,
                 std::ostream& err, ParsedArgs* parsed, int* exit);

// "0,4.5,8" -> {0, 4.5, 8}; false on anything that is not a number list.
bool ParseDoubleList(const std::string& text, std::vector<double>* out);
// "1-7,7-9" -> {{1,7},{7,9}}; "1,5" -> {{1,1},{5,5}} when allow_single.
bool ParseIntPairs(const std::string& text, bool allow_single,
                   std::vector<std::pair<int, int>>* out);
// a whole-string integer
bool ParseInt(const std::string& text, int* out);

}  // namespace segfill::cli
