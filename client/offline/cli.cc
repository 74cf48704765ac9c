#include "offline/cli.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <sstream>

#include "engine/edit_distance.h"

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

std::string NearestName(const std::string& name, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_distance = std::max<size_t>(2, name.size() / 3) + 1;
  for (const std::string& c : candidates) {
    // a prefix of a long name is as good as a near miss ("--lab" for "--label")
    const size_t d = c.starts_with(name) && name.size() >= 3 ? 1 : EditDistance(name, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

std::string ParsedArgs::Get(const std::string& name, const std::string& fallback) const {
  const auto it = values.find(name);
  return it == values.end() || it->second.empty() ? fallback : it->second.back();
}

bool ParseArgs(std::span<const std::string> args, const CommandSpec& spec, ParsedArgs* parsed,
               std::string* error) {
  for (const std::string& a : args) {
    if (a == "--") break;
    if (a == "--help" || a == "-h") {
      parsed->help = true;
      return true;
    }
  }
  CLI::App app(spec.description, spec.name);
  app.set_help_flag();  // --help is found above, before any other error
  app.allow_extras(true);
  std::vector<std::vector<std::string>> values(spec.options.size());
  std::vector<CLI::Option*> options;
  std::vector<std::string> names;
  for (size_t k = 0; k < spec.options.size(); ++k) {
    const OptionSpec& o = spec.options[k];
    names.push_back(o.name);
    if (o.value_name.empty()) {
      options.push_back(app.add_flag("--" + o.name)->disable_flag_override());
    } else {
      options.push_back(app.add_option("--" + o.name, values[k])
                            ->type_name(o.value_name)
                            ->expected(1)
                            ->allow_extra_args(false)
                            ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll));
    }
  }
  std::vector<std::string> positional;
  if (spec.max_positional != 0) app.add_option("args", positional)->expected(0, 1 << 30);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // what CLI11 reads
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    // name the option CLI11 complains about in our words
    const std::string what = e.what();
    const OptionSpec* about = nullptr;
    for (const OptionSpec& o : spec.options) {
      const bool named = what.find("--" + o.name + ":") != std::string::npos ||
                         what.starts_with(o.name + " ") || what.starts_with("--" + o.name + " ");
      if (named && (!about || o.name.size() > about->name.size())) about = &o;
    }
    if (!about) {
      *error = what;
    } else if (about->value_name.empty()) {
      *error = "--" + about->name + " takes no value";
    } else {
      *error = "--" + about->name + " needs a value (" + about->value_name + ")";
    }
    return false;
  }
  for (const std::string& extra : app.remaining()) {
    if (extra == "--") continue;
    if (extra.size() > 1 && extra[0] == '-') {
      std::string name = extra.substr(extra.starts_with("--") ? 2 : 1);
      name = name.substr(0, name.find('='));
      *error = "unknown option " + extra.substr(0, extra.find('='));
      if (const std::string near = NearestName(name, names); !near.empty()) {
        *error += "; did you mean --" + near + "?";
      }
      return false;
    }
    positional.push_back(extra);
  }
  for (size_t k = 0; k < spec.options.size(); ++k) {
    const OptionSpec& o = spec.options[k];
    const size_t given = options[k]->count();
    if (given == 0) continue;
    if (given > 1 && !o.repeated) {
      *error = "--" + o.name + " given more than once";
      return false;
    }
    auto& slot = parsed->values[o.name];
    if (o.value_name.empty()) {
      slot.assign(given, "");
    } else {
      slot = values[k];
    }
  }
  parsed->positional = std::move(positional);
  const int n = static_cast<int>(parsed->positional.size());
  if (n < spec.min_positional || (spec.max_positional >= 0 && n > spec.max_positional)) {
    *error = n < spec.min_positional ? "missing argument"
                                     : "too many arguments (" + parsed->positional.back() + ")";
    return false;
  }
  return true;
}

std::string Usage(const CommandSpec& spec, const std::string& program) {
  std::string u = "usage: " + program + " " + spec.name + " " + spec.synopsis + "\n\n" +
                  spec.description + "\n\noptions:\n";
  std::vector<std::pair<std::string, std::string>> rows;
  for (const OptionSpec& o : spec.options) {
    rows.emplace_back("--" + o.name + (o.value_name.empty() ? "" : " " + o.value_name),
                      o.help + (o.repeated ? " (repeatable)" : ""));
  }
  rows.emplace_back("--help", "show this help");
  size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.first.size());
  for (const auto& [left, right] : rows) {
    std::string text = right;  // a help text's further lines under its first
    for (size_t at = text.find('\n'); at != std::string::npos; at = text.find('\n', at + 1)) {
      text.insert(at + 1, std::string(width + 4, ' '));
    }
    u += "  " + left + std::string(width - left.size() + 2, ' ') + text + "\n";
  }
  return u;
}

bool ParseOrExit(std::span<const std::string> args, const CommandSpec& spec, std::ostream& out,
                 std::ostream& err, ParsedArgs* parsed, int* exit, const std::string& program) {
  std::string error;
  if (!ParseArgs(args, spec, parsed, &error)) {
    err << program << " " << spec.name << ": " << error << "\n\n" << Usage(spec, program);
    *exit = kExitUsage;
    return false;
  }
  if (parsed->help) {
    out << Usage(spec, program);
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
