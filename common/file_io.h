// Reading and writing files so that nothing recorded is lost: atomic
// replacement (readers see the old file or the complete new one, never a
// partial write; concurrent writers never share a temporary file) and durable
// appends (one write, then fsync). Plain functions; safe from any thread for
// distinct paths, and for the same path as far as the file system's rename and
// O_APPEND semantics go.
#pragma once

#include <string>

namespace wiser::common {

// The whole file as bytes. Throws std::runtime_error naming the path and the
// system's reason.
std::string ReadFile(const std::string& path);

// A temporary name beside `path`, unique to this process, thread and call
// ("<path>.<pid>-<thread>-<n>.part"), so that writers of the same file (threads
// or processes) cannot collide.
std::string UniqueTemporaryPath(const std::string& path);

// Writes `bytes` to a unique temporary file beside `path`, flushes it to disk
// and renames it over `path`. The parent folder must exist. Throws
// std::runtime_error naming the file on any failure; the temporary file is
// removed then.
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// Renames `temporary` over `path` (same folder); removes `temporary` and throws
// std::runtime_error naming both on failure.
void CommitTemporaryFile(const std::string& temporary, const std::string& path);

// Appends `bytes` to `path` (created if missing) with one write call and
// fsyncs it, so that a crash leaves at most a torn tail. Throws
// std::runtime_error naming the file.
void AppendDurably(const std::string& path, const std::string& bytes);

}  // namespace wiser::common
