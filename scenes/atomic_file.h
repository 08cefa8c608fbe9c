// Atomic file replacement: readers see the old file or the complete new one,
// never a partial write, and concurrent writers never share a temporary file.
#pragma once

#include <string>

namespace wiser::scenes {

// A temporary name beside `path`, unique to this process, thread and call
// ("<path>.<pid>-<thread>-<n>.part"), so that writers of the same file (threads
// or processes) cannot collide.
std::string UniqueTemporaryPath(const std::string& path);

// Writes `bytes` to a unique temporary file beside `path`, flushes it to disk
// and renames it over `path`. Throws std::runtime_error naming the file on any
// failure; the temporary file is removed then.
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// Renames `temporary` over `path` (same folder); removes `temporary` and throws
// std::runtime_error naming both on failure.
void CommitTemporaryFile(const std::string& temporary, const std::string& path);

}  // namespace wiser::scenes
