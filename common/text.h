// Small text helpers shared by every library: joining lists, fixed-width hex,
// numbers in their shortest readable form. Pure functions; safe from any
// thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace wiser::common {

// "a, b, c" for Join({"a", "b", "c"}); "" for an empty list.
std::string Join(const std::vector<std::string>& items, const std::string& separator = ", ");

// 16 lower-case hex digits, zero-padded: "00000000000000ff".
std::string Hex64(std::uint64_t value);

// Lower-case hex of every byte: "00ff10".
std::string HexBytes(const std::string& bytes);

// The words as a POSIX shell reads them back: a word of only letters, digits
// and `-_./=:,+@%` as it is, any other in single quotes ('it'\''s'); "" as ''.
// ShellQuoted({"wiser", "eval", "--filter", "^a$"}) == "wiser eval --filter '^a$'".
std::string ShellQuoted(const std::vector<std::string>& words);

// printf's %g: "0.05", "1e-06", "20".
std::string ShortNumber(double value);

}  // namespace wiser::common
