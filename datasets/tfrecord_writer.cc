#include "datasets/tfrecord_writer.h"

#include <nmmintrin.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace wiser::datasets {
namespace {

constexpr std::uint32_t kPolynomial = 0x82f63b78u;  // CRC-32C, reflected

std::array<std::uint32_t, 256> MakeTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ kPolynomial : c >> 1;
    table[i] = c;
  }
  return table;
}

std::uint32_t Crc32cTable(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> kTable = MakeTable();
  for (std::size_t i = 0; i < n; ++i) crc = kTable[(crc ^ p[i]) & 0xff] ^ (crc >> 8);
  return crc;
}

__attribute__((target("sse4.2"))) std::uint32_t Crc32cHardware(std::uint32_t crc,
                                                                const std::uint8_t* p,
                                                                std::size_t n) {
  std::uint64_t c = crc;
  for (; n >= 8; n -= 8, p += 8) {
    std::uint64_t word;
    std::memcpy(&word, p, 8);
    c = _mm_crc32_u64(c, word);
  }
  std::uint32_t c32 = static_cast<std::uint32_t>(c);
  for (; n > 0; --n, ++p) c32 = _mm_crc32_u8(c32, *p);
  return c32;
}

}  // namespace

std::uint32_t Crc32c(const void* data, std::size_t n) {
  static const bool kHardware = __builtin_cpu_supports("sse4.2");
  const auto* p = static_cast<const std::uint8_t*>(data);
  const std::uint32_t crc = kHardware ? Crc32cHardware(0xffffffffu, p, n)
                                      : Crc32cTable(0xffffffffu, p, n);
  return crc ^ 0xffffffffu;
}

std::uint32_t MaskedCrc32c(const void* data, std::size_t n) {
  const std::uint32_t crc = Crc32c(data, n);
  return ((crc >> 15) | (crc << 17)) + 0xa282ead8u;
}

TfRecordWriter::TfRecordWriter(std::string path)
    : path_(std::move(path)), partial_(path_ + "." + std::to_string(::getpid()) + ".part") {
  file_ = std::fopen(partial_.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("tfrecord: cannot create " + partial_ + ": " + std::strerror(errno));
  }
}

TfRecordWriter::~TfRecordWriter() {
  if (file_ != nullptr) {
    std::fclose(file_);
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);
  }
}

void TfRecordWriter::Put(const void* data, std::size_t n) {
  if (std::fwrite(data, 1, n, file_) != n) {
    throw std::runtime_error("tfrecord: cannot write " + partial_ + ": " + std::strerror(errno));
  }
  bytes_ += n;
}

void TfRecordWriter::Write(const std::string& record) {
  const std::uint64_t length = record.size();  // little-endian hosts only, as Parquet
  const std::uint32_t length_crc = MaskedCrc32c(&length, sizeof length);
  const std::uint32_t data_crc = MaskedCrc32c(record.data(), record.size());
  Put(&length, sizeof length);
  Put(&length_crc, sizeof length_crc);
  Put(record.data(), record.size());
  Put(&data_crc, sizeof data_crc);
}

void TfRecordWriter::Close() {
  if (file_ == nullptr) throw std::logic_error("tfrecord: " + path_ + " closed twice");
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  std::error_code error;
  if (closed) std::filesystem::rename(partial_, path_, error);
  if (!closed || error) {
    std::filesystem::remove(partial_, error);
    throw std::runtime_error("tfrecord: cannot write " + path_);
  }
}

}  // namespace wiser::datasets
