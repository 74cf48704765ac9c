// segfill trace summarize: a run's contact traces (traces.csv, output.traces
// of its scene) per contact: peak overlap and normal force, time in contact
// and the rebound's restitution.
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "analysis/bed_readers.h"
#include "analysis/trace_summary.h"
#include "offline/commands.h"

namespace segfill::cli {
namespace {

CommandSpec SummarizeSpec() {
  return {"trace summarize",
          "TRACES.csv|JOB [--json]",
          "Summarises each contact of a run's traces.csv (docs/outputs.md), or of a daemon's\n"
          "job (fetched into the cache, with --server and --token as other remote commands):\n"
          "its rows a trace\n"
          "interval apart from first touch to last, with the peak overlap (m), the peak\n"
          "normal force (N), the time in contact (s), the largest |F_t|/F_n, and the\n"
          "rebound's restitution from its first and last rows: normal -v_n,out/v_n,in and\n"
          "tangential v_t,out/v_t,in (the contact point's tangential velocity, the last\n"
          "row's along the first's). Of a contact still touching when the run ended they\n"
          "are its last row's, not a rebound's.",
          {{"json", "", "print one JSON object instead of the table"}},
          1,
          1};
}

std::string Number(double v) {
  if (v != v) return "-";  // NaN: undefined
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

std::string Pad(std::string s, size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

void PrintTable(const std::string& file, size_t rows,
                const std::vector<analysis::ContactSummary>& contacts, std::ostream& out) {
  out << file << ": " << contacts.size() << (contacts.size() == 1 ? " contact" : " contacts")
      << " in " << rows << (rows == 1 ? " row" : " rows") << "\n\n";
  const std::vector<std::string> header = {
      "contact",      "first step",  "rows", "duration (s)", "peak overlap (m)",
      "peak F_n (N)", "max F_t/F_n", "e_n",  "e_t"};
  std::vector<std::vector<std::string>> table = {header};
  for (const analysis::ContactSummary& c : contacts) {
    table.push_back({analysis::ContactLabel(c.i, c.j, c.wall), std::to_string(c.first_step),
                     std::to_string(c.rows), Number(c.duration), Number(c.peak_overlap),
                     Number(c.peak_normal_force), Number(c.max_friction_ratio),
                     Number(c.restitution_normal), Number(c.restitution_tangential)});
  }
  std::vector<size_t> width(header.size(), 0);
  for (const auto& row : table)
    for (size_t k = 0; k < row.size(); ++k) width[k] = std::max(width[k], row[k].size() + 2);
  for (const auto& row : table) {
    std::string line;
    for (size_t k = 0; k < row.size(); ++k) line += Pad(row[k], width[k]);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out << line << "\n";
  }
  bool undefined = false;
  for (const analysis::ContactSummary& c : contacts)
    undefined |= c.restitution_normal != c.restitution_normal ||
                 c.restitution_tangential != c.restitution_tangential;
  if (undefined) out << "\n-: undefined (no approach, or no tangential velocity)\n";
}

int RunSummarize(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  ParsedArgs parsed;
  int exit = kExitOk;
  const CommandSpec spec = SummarizeSpec();
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  const std::string& file = parsed.positional[0];
  std::string text, error;
  std::vector<analysis::TraceRow> rows;
  if (!analysis::ReadTextFile(file, &text, &error)) {
    err << "segfill trace summarize: " << error << "\n";
    return kExitRuntime;
  }
  if (!analysis::ParseTraceCsv(text, &rows, &error)) {
    err << "segfill trace summarize: " << file << ": " << error << "\n";
    return kExitRuntime;
  }
  const std::vector<analysis::ContactSummary> contacts = analysis::SummarizeContacts(rows);
  if (parsed.Has("json")) {
    out << analysis::ContactSummariesJson(contacts) << "\n";
  } else {
    PrintTable(file, rows.size(), contacts, out);
  }
  return kExitOk;
}

}  // namespace

int RunTrace(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  if (!args.empty() && args[0] == "summarize") return RunSummarize(args.subspan(1), out, err);
  const bool help = !args.empty() && (args[0] == "--help" || args[0] == "-h");
  std::ostream& to = help ? out : err;
  if (!help) {
    to << "segfill trace: "
       << (args.empty() ? std::string("missing subcommand")
                        : std::string("unknown subcommand '") + args[0] + "'")
       << "\n\n";
  }
  to << "usage: segfill trace summarize TRACES.csv|JOB [--json]\n\n"
        "subcommands:\n"
        "  summarize   per contact of a run's traces.csv: peak overlap and force, time in\n"
        "              contact, restitution (segfill trace summarize --help)\n";
  return help ? kExitOk : kExitUsage;
}

}  // namespace segfill::cli
