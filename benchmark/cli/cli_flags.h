// Strict command-line flags for the `wiser` subcommands.
//
// Each flag is --kebab-case with help text, a default and its valid values;
// `--name value` and `--name=value` are accepted; unknown flags, missing
// values and out-of-range values throw UsageError (exit code 2) with a message
// that names the flag and what is valid.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace wiser::benchmark {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FlagParser {
 public:
  FlagParser(std::string command, std::string summary);

  void AddString(const std::string& name, std::string* value, const std::string& help);
  void AddInt(const std::string& name, int* value, const std::string& help, int min, int max);
  void AddDouble(const std::string& name, double* value, const std::string& help, double min,
                 double max);
  void AddBool(const std::string& name, bool* value, const std::string& help);
  // A string restricted to `choices`.
  void AddChoice(const std::string& name, std::string* value, const std::string& help,
                 std::vector<std::string> choices);

  // Parses `args` (without the command words). Returns false if --help was
  // given (the caller prints Help() and exits 0).
  bool Parse(const std::vector<std::string>& args);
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
  std::vector<Flag> flags_;
};

// Separates positional arguments (run folders) from flags: an argument that
// does not start with "--" (or is not "-h") and does not follow a "--flag"
// without "=" is positional. For commands whose flags all take a value.
std::vector<std::string> SplitPositionals(const std::vector<std::string>& args,
                                          std::vector<std::string>* flags);

}  // namespace wiser::benchmark
