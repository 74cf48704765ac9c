#include "offline/cli.h"

#include <algorithm>
#include <charconv>
#include <sstream>

namespace segfill::cli {
namespace {

std::vector<std::string> SplitComma(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) parts.push_back(part);
  if (!text.empty() && text.back() == ',') parts.emplace_back();
  return parts;
}

bool ParseDouble(const std::string& s, double* v) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *v);
  return !s.empty() && ec == std::errc() && ptr == s.data() + s.size();
}

}  // namespace

std::string ParsedArgs::Get(const std::string& name, const std::string& fallback) const {
  const auto it = values.find(name);
  return it == values.end() || it->second.empty() ? fallback : it->second.back();
}

bool ParseArgs(std::span<const std::string> args, const CommandSpec& spec, ParsedArgs* parsed,
               std::string* error) {
  bool options_done = false;
  for (size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    if (options_done || a.size() < 2 || a[0] != '-' || (a[1] != '-' && a != "-h")) {
      parsed->positional.push_back(a);
      continue;
    }
    if (a == "--") {
      options_done = true;
      continue;
    }
    if (a == "--help" || a == "-h") {
      parsed->help = true;
      return true;
    }
    std::string name = a.substr(2);
    std::string value;
    const size_t eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const auto it = std::find_if(spec.options.begin(), spec.options.end(),
                                 [&](const OptionSpec& o) { return o.name == name; });
    if (it == spec.options.end()) {
      *error = "unknown option --" + name;
      return false;
    }
    if (it->value_name.empty()) {
      if (inline_value) {
        *error = "--" + name + " takes no value";
        return false;
      }
    } else if (!inline_value) {
      if (k + 1 >= args.size()) {
        *error = "--" + name + " needs a value (" + it->value_name + ")";
        return false;
      }
      value = args[++k];
    }
    auto& slot = parsed->values[name];
    if (!slot.empty() && !it->repeated) {
      *error = "--" + name + " given more than once";
      return false;
    }
    slot.push_back(value);
  }
  const int n = static_cast<int>(parsed->positional.size());
  if (n < spec.min_positional || (spec.max_positional >= 0 && n > spec.max_positional)) {
    *error = n < spec.min_positional ? "missing argument" : "too many arguments";
    return false;
  }
  return true;
}

std::string Usage(const CommandSpec& spec) {
  std::string u = "usage: segfill " + spec.name + " " + spec.synopsis + "\n\n" + spec.description +
                  "\n\noptions:\n";
  std::vector<std::pair<std::string, std::string>> rows;
  for (const OptionSpec& o : spec.options) {
    rows.emplace_back("--" + o.name + (o.value_name.empty() ? "" : " " + o.value_name),
                      o.help + (o.repeated ? " (repeatable)" : ""));
  }
  rows.emplace_back("--help", "show this help");
  size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.first.size());
  for (const auto& [left, right] : rows) {
    u += "  " + left + std::string(width - left.size() + 2, ' ') + right + "\n";
  }
  return u;
}

bool ParseOrExit(std::span<const std::string> args, const CommandSpec& spec, std::ostream& out,
                 std::ostream& err, ParsedArgs* parsed, int* exit) {
  std::string error;
  if (!ParseArgs(args, spec, parsed, &error)) {
    err << "segfill " << spec.name << ": " << error << "\n\n" << Usage(spec);
    *exit = kExitUsage;
    return false;
  }
  if (parsed->help) {
    out << Usage(spec);
    *exit = kExitOk;
    return false;
  }
  return true;
}

bool ParseDoubleList(const std::string& text, std::vector<double>* out) {
  out->clear();
  for (const std::string& part : SplitComma(text)) {
    double v = 0.0;
    if (!ParseDouble(part, &v)) return false;
    out->push_back(v);
  }
  return !out->empty();
}

bool ParseInt(const std::string& text, int* out) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), *out);
  return !text.empty() && ec == std::errc() && ptr == text.data() + text.size();
}

bool ParseIntPairs(const std::string& text, bool allow_single,
                   std::vector<std::pair<int, int>>* out) {
  out->clear();
  for (const std::string& part : SplitComma(text)) {
    const size_t dash = part.find('-', 1);
    int a = 0;
    int b = 0;
    if (dash == std::string::npos) {
      if (!allow_single || !ParseInt(part, &a)) return false;
      b = a;
    } else if (!ParseInt(part.substr(0, dash), &a) || !ParseInt(part.substr(dash + 1), &b)) {
      return false;
    }
    out->emplace_back(a, b);
  }
  return !out->empty();
}

}  // namespace segfill::cli
