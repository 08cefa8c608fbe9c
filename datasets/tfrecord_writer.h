// TFRecord files, the container of TFDS and RLDS datasets: each record is
//   uint64 length, uint32 masked CRC-32C of the length's 8 bytes,
//   the bytes, uint32 masked CRC-32C of the bytes
// (little-endian; mask: ((crc >> 15) | (crc << 17)) + 0xa282ead8), as
// TensorFlow's record_writer writes them.
//
// The file is written to "<path>.<pid>.part" and renamed by Close(). Not
// thread-safe; one writer per file.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace wiser::datasets {

// CRC-32C (Castagnoli, reflected polynomial 0x82f63b78) of `n` bytes; the
// SSE4.2 instruction where the CPU has it, a table otherwise.
std::uint32_t Crc32c(const void* data, std::size_t n);
// TFRecord's masked form of Crc32c.
std::uint32_t MaskedCrc32c(const void* data, std::size_t n);

class TfRecordWriter {
 public:
  // Throws std::runtime_error naming the path.
  explicit TfRecordWriter(std::string path);
  ~TfRecordWriter();  // an unclosed file is removed
  TfRecordWriter(const TfRecordWriter&) = delete;
  TfRecordWriter& operator=(const TfRecordWriter&) = delete;

  void Write(const std::string& record);
  // Closes the file and renames it into place.
  void Close();
  std::uint64_t bytes() const { return bytes_; }

 private:
  void Put(const void* data, std::size_t n);

  std::string path_, partial_;
  std::FILE* file_ = nullptr;
  std::uint64_t bytes_ = 0;
};

}  // namespace wiser::datasets
