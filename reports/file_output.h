// Writing report files: atomically (a temporary file in the same folder,
// then rename), so a reader never sees half a file; and media, hard-linked
// where the file system allows, else copied.
#pragma once

#include <map>
#include <string>

namespace wiser::reports {

// Writes `contents` to `path`, creating the parent folders. Throws
// std::runtime_error naming the path and the system's reason.
void WriteTextFile(const std::string& path, const std::string& contents);

// Writes each name -> contents pair into `dir`.
void WriteFiles(const std::string& dir, const std::map<std::string, std::string>& files);

// Puts a copy of `from` at `to` (a hard link if possible, else a byte copy),
// replacing what is there. Throws std::runtime_error naming both paths.
void CopyMedia(const std::string& from, const std::string& to);

}  // namespace wiser::reports
