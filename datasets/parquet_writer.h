// A Parquet file writer for the columns the exported datasets need: scalar
// and list columns of booleans, 32/64-bit integers, floats, doubles and UTF-8
// strings, and nested lists of doubles (LeRobot's [3][1][1] image statistics),
// in one or more row groups.
//
// Debian 12 packages no Arrow or Parquet library, so the file is written here
// from the format's specification (apache/parquet-format): every column chunk
// is one uncompressed version-1 data page, PLAIN-encoded, with RLE
// repetition/definition levels for list columns; the page headers and the
// footer (FileMetaData) are Thrift structs serialised with Debian's libthrift
// compact protocol, with the field ids of parquet.thrift. Every column is
// REQUIRED and a list column is the standard three-level LIST
// (`required group NAME (LIST) { repeated group list { required T element } }`),
// which pyarrow reads as list<T>, and HF datasets as a Sequence; a column of
// depth d nests d such groups (list<list<list<double>>> for d = 3). The
// independent readers of tests/datasets check the files.
//
// Use: declare the columns, fill a ParquetColumns with a row group's values,
// WriteRowGroup, repeat, then Close. The file is written to
// "<path>.<pid>.part" and renamed to <path> by Close, so an interrupted write
// never leaves a file that looks complete. Not thread-safe; one writer per
// file.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace wiser::datasets {

enum class ParquetType { kBoolean, kInt32, kInt64, kFloat, kDouble, kString };

struct ParquetColumnSpec {
  std::string name;
  ParquetType type = ParquetType::kFloat;
  bool list = false;  // each row a list of values (any length, 0 included)
  int depth = 1;      // list columns: lists of lists (2, 3, ...) of one shape per row
};

// The values of one column for one row group, PLAIN-encoded as they are added.
class ParquetColumn {
 public:
  explicit ParquetColumn(ParquetColumnSpec spec) : spec_(std::move(spec)) {}
  const ParquetColumnSpec& spec() const { return spec_; }

  // One row of a scalar column. Throws std::logic_error if the type or the
  // kind (scalar/list) does not match the spec.
  void AddBool(bool v);
  void AddInt32(std::int32_t v);
  void AddInt64(std::int64_t v);
  void AddFloat(float v);
  void AddDouble(double v);
  void AddString(const std::string& v);
  // One row of a list column.
  void AddFloatList(const float* v, std::size_t n);
  void AddDoubleList(const double* v, std::size_t n);
  void AddInt64List(const std::int64_t* v, std::size_t n);
  void AddStringList(const std::vector<std::string>& v);
  // One row of a nested double column of the spec's depth: `v` holds the
  // values in row-major order of `shape` (shape.size() == depth, no zero
  // dimension). Throws std::invalid_argument for another shape.
  void AddDoubleTensor(const double* v, const std::vector<std::size_t>& shape);

  std::size_t rows() const { return rows_; }
  std::size_t values() const { return values_; }
  // The encoded size of the values so far (what a row group adds to a file,
  // less its page headers).
  std::size_t bytes() const { return plain_.size() + bools_.size() / 8 + rep_.size() / 2; }

 private:
  friend class ParquetFileWriter;
  void Check(ParquetType type, bool list, int depth = 1) const;
  void EndListRow(std::size_t n);

  ParquetColumnSpec spec_;
  std::string plain_;                 // PLAIN values (booleans packed at write)
  std::vector<std::uint8_t> bools_;   // booleans before packing
  std::vector<std::uint8_t> rep_, def_;  // repetition and definition levels, list columns only
  std::size_t rows_ = 0, values_ = 0;
};

class ParquetFileWriter {
 public:
  // Opens "<path>.<pid>.part". Throws std::runtime_error naming the path.
  ParquetFileWriter(std::string path, std::vector<ParquetColumnSpec> columns);
  ~ParquetFileWriter();  // an unclosed file is removed
  ParquetFileWriter(const ParquetFileWriter&) = delete;
  ParquetFileWriter& operator=(const ParquetFileWriter&) = delete;

  // Fresh, empty columns of this file's schema, for one row group.
  std::vector<ParquetColumn> NewColumns() const;
  // Writes one row group. Throws std::invalid_argument if the columns are not
  // this file's schema in order or their row counts differ.
  void WriteRowGroup(const std::vector<ParquetColumn>& columns);
  // Writes the footer with `key_value_metadata` (e.g. {"huggingface", json}),
  // closes the file and renames it into place. Throws std::runtime_error.
  void Close(const std::vector<std::pair<std::string, std::string>>& key_value_metadata);
  // Bytes written so far (header and row groups).
  std::int64_t bytes() const { return offset_; }

 private:
  struct ChunkMeta {
    std::int64_t offset = 0, size = 0, num_values = 0;
  };
  struct RowGroupMeta {
    std::vector<ChunkMeta> chunks;
    std::int64_t rows = 0, bytes = 0, offset = 0;
  };
  void Write(const std::string& bytes);

  std::string path_, partial_;
  std::vector<ParquetColumnSpec> columns_;
  std::FILE* file_ = nullptr;
  std::int64_t offset_ = 0;
  std::int64_t rows_ = 0;
  std::vector<RowGroupMeta> row_groups_;
};

}  // namespace wiser::datasets
