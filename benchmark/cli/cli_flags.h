// Strict command-line flags for the `wiser` subcommands.
//
// Each flag is --kebab-case with help text, a default and its valid values;
// `--name value` and `--name=value` are accepted; unknown flags (with the
// nearest valid one suggested), missing values and out-of-range values throw
// UsageError (exit code 2) with a message that names the flag and what is
// valid. Messages do not repeat the command: main() prefixes "wiser CMD: ".
#pragma once

#include <functional>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

namespace wiser::benchmark {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FlagParser {
 public:
  // `usage` follows "usage: wiser COMMAND " in Help(), e.g. "RUN... [flags]".
  FlagParser(std::string command, std::string summary, std::string usage = "[flags]");

  void AddString(const std::string& name, std::string* value, const std::string& help);
  void AddInt(const std::string& name, int* value, const std::string& help, int min, int max);
  // An integer flag that may be absent (`value` stays unset unless given).
  void AddOptionalInt(const std::string& name, std::optional<int>* value, const std::string& help,
                      int min, int max);
  void AddDouble(const std::string& name, double* value, const std::string& help, double min,
                 double max);
  void AddBool(const std::string& name, bool* value, const std::string& help);
  // A string restricted to `choices`.
  void AddChoice(const std::string& name, std::string* value, const std::string& help,
                 std::vector<std::string> choices);

  // Parses `args` (without the command words). Returns false if --help was
  // given (the caller prints Help() and exits 0).
  bool Parse(const std::vector<std::string>& args);
  // For commands that take folders as positional arguments: splits them from
  // the flags (SplitPositionals) into `positionals` and parses the flags.
  // Returns false after printing Help() to stdout if --help was given.
  bool ParseWithPositionals(const std::vector<std::string>& args,
                            std::vector<std::string>* positionals);
  std::string Help() const;

 private:
  struct Flag {
    std::string name;
    std::string help;
    std::string default_text;
    std::string valid_text;
    bool is_bool = false;
    std::function<void(const std::string&)> set;
  };
  void Add(Flag flag);  // throws std::logic_error for a name registered twice

  std::string command_;
  std::string summary_;
  std::string usage_;
  std::vector<Flag> flags_;
};

// The name in `candidates` nearest to `name` by edit distance, if it is close
// enough to be a typo (at most max(2, |name| / 3) edits), else "".
std::string NearestName(const std::string& name, const std::vector<std::string>& candidates);

// Separates positional arguments (run folders) from flags: an argument that
// does not start with "--" (or is not "-h") and does not follow a "--flag"
// without "=" is positional. For commands whose flags all take a value.
std::vector<std::string> SplitPositionals(const std::vector<std::string>& args,
                                          std::vector<std::string>* flags);

}  // namespace wiser::benchmark
