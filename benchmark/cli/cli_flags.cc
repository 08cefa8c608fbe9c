#include "benchmark/cli/cli_flags.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>

namespace wiser::benchmark {

namespace {

// Levenshtein distance, for the "did you mean" of an unknown flag.
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string NearestName(const std::string& name, const std::vector<std::string>& candidates) {
  std::string nearest;
  size_t best = std::max<size_t>(2, name.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const size_t d = EditDistance(name, c);
    if (d < best) {
      best = d;
      nearest = c;
    }
  }
  return nearest;
}

FlagParser::FlagParser(std::string command, std::string summary, std::string usage)
    : command_(std::move(command)), summary_(std::move(summary)), usage_(std::move(usage)) {}

void FlagParser::Add(Flag flag) {
  for (const auto& f : flags_) {
    if (f.name == flag.name) {
      throw std::logic_error("wiser " + command_ + ": flag --" + flag.name +
                             " is registered twice");
    }
  }
  flags_.push_back(std::move(flag));
}

void FlagParser::AddString(const std::string& name, std::string* value, const std::string& help) {
  Add({name, help, *value, "any text", false, [value](const std::string& text) { *value = text; }});
}

namespace {

// `text` as an integer in [min, max]; throws UsageError naming --name.
int ParseIntFlag(const std::string& name, const std::string& text, int min, int max,
                 const std::string& valid) {
  int parsed = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (ec != std::errc() || end != text.data() + text.size() || parsed < min || parsed > max) {
    throw UsageError("--" + name + ": '" + text + "' is invalid; valid: " + valid);
  }
  return parsed;
}

std::string IntRange(int min, int max) {
  return "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
}

}  // namespace

void FlagParser::AddInt(const std::string& name, int* value, const std::string& help, int min,
                        int max) {
  const std::string valid = IntRange(min, max);
  Add({name, help, std::to_string(*value), valid, false,
       [=](const std::string& text) { *value = ParseIntFlag(name, text, min, max, valid); }});
}

void FlagParser::AddOptionalInt(const std::string& name, std::optional<int>* value,
                                const std::string& help, int min, int max) {
  const std::string valid = IntRange(min, max);
  Add({name, help, value->has_value() ? std::to_string(**value) : "", valid, false,
       [=](const std::string& text) { *value = ParseIntFlag(name, text, min, max, valid); }});
}

void FlagParser::AddDouble(const std::string& name, double* value, const std::string& help,
                           double min, double max) {
  std::ostringstream valid;
  valid << "a number in [" << min << ", " << max << "]";
  std::ostringstream def;
  def << *value;
  Add({name, help, def.str(), valid.str(), false,
       [=, valid = valid.str()](const std::string& text) {
         double parsed = 0;
         const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), parsed);
         if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(parsed) ||
             parsed < min || parsed > max) {
           throw UsageError("--" + name + ": '" + text + "' is invalid; valid: " + valid);
         }
         *value = parsed;
       }});
}

void FlagParser::AddBool(const std::string& name, bool* value, const std::string& help) {
  Add({name, help, *value ? "true" : "false", "true or false", true, [=](const std::string& text) {
         if (text == "true" || text == "1") {
           *value = true;
         } else if (text == "false" || text == "0") {
           *value = false;
         } else {
           throw UsageError("--" + name + ": '" + text + "' is invalid; valid: true or false");
         }
       }});
}

void FlagParser::AddChoice(const std::string& name, std::string* value, const std::string& help,
                           std::vector<std::string> choices) {
  std::string valid;
  for (const auto& c : choices) valid += (valid.empty() ? "" : ", ") + c;
  Add({name, help, *value, valid, false, [=](const std::string& text) {
         for (const auto& c : choices) {
           if (c == text) {
             *value = text;
             return;
           }
         }
         throw UsageError("--" + name + ": '" + text + "' is invalid; valid: " + valid);
       }});
}

bool FlagParser::Parse(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") return false;
    if (arg.rfind("--", 0) != 0) {
      throw UsageError("unexpected argument '" + arg + "'; usage: wiser " + command_ + " " +
                       usage_ + " (see --help)");
    }
    std::string name = arg.substr(2), value;
    bool has_value = false;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    Flag* flag = nullptr;
    for (auto& f : flags_) {
      if (f.name == name) flag = &f;
    }
    if (flag == nullptr) {
      std::string valid;
      std::vector<std::string> names;
      for (const auto& f : flags_) {
        valid += (valid.empty() ? "--" : ", --") + f.name;
        names.push_back(f.name);
      }
      const std::string nearest = NearestName(name, names);
      throw UsageError("unknown flag '--" + name + "'" +
                       (nearest.empty() ? "" : "; did you mean '--" + nearest + "'?") +
                       " valid: " + (valid.empty() ? "none" : valid));
    }
    if (!has_value) {
      if (flag->is_bool && (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0)) {
        value = "true";
      } else if (i + 1 < args.size()) {
        value = args[++i];
      } else {
        throw UsageError("--" + name + ": missing value; valid: " + flag->valid_text);
      }
    }
    flag->set(value);
  }
  return true;
}

bool FlagParser::ParseWithPositionals(const std::vector<std::string>& args,
                                      std::vector<std::string>* positionals) {
  std::vector<std::string> flags;
  *positionals = SplitPositionals(args, &flags);
  if (Parse(flags)) return true;
  std::cout << Help();
  return false;
}

std::string FlagParser::Help() const {
  std::ostringstream out;
  out << "usage: wiser " << command_ << " " << usage_ << "\n" << summary_ << "\n";
  if (!flags_.empty()) out << "\nflags:\n";
  for (const auto& f : flags_) {
    out << "  --" << f.name << "\n      " << f.help
        << "\n      default: " << (f.default_text.empty() ? "(none)" : f.default_text)
        << "; valid: " << f.valid_text << "\n";
  }
  return out.str();
}

std::vector<std::string> SplitPositionals(const std::vector<std::string>& args,
                                          std::vector<std::string>* flags) {
  std::vector<std::string> positionals;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) == 0 || a == "-h") {
      flags->push_back(a);
      if (a.find('=') == std::string::npos && a != "--help" && a != "-h" && i + 1 < args.size()) {
        flags->push_back(args[++i]);
      }
    } else {
      positionals.push_back(a);
    }
  }
  return positionals;
}

}  // namespace wiser::benchmark
