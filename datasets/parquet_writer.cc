#include "datasets/parquet_writer.h"

#include <thrift/protocol/TCompactProtocol.h>
#include <thrift/transport/TBufferTransports.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>

namespace wiser::datasets {
namespace {

using apache::thrift::protocol::TCompactProtocolT;
using apache::thrift::protocol::TType;
using apache::thrift::transport::TMemoryBuffer;

// Enum values of parquet.thrift.
enum : std::int32_t {
  kTypeBoolean = 0, kTypeInt32 = 1, kTypeInt64 = 2, kTypeFloat = 4, kTypeDouble = 5,
  kTypeByteArray = 6,
};
enum : std::int32_t { kRequired = 0, kRepeated = 2 };
enum : std::int32_t { kConvertedUtf8 = 0, kConvertedList = 3 };
enum : std::int32_t { kEncodingPlain = 0, kEncodingRle = 3 };
enum : std::int32_t { kCodecUncompressed = 0 };
enum : std::int32_t { kPageData = 0 };
constexpr std::int16_t kLogicalString = 1, kLogicalList = 3;  // LogicalType union members

std::int32_t PhysicalType(ParquetType t) {
  switch (t) {
    case ParquetType::kBoolean: return kTypeBoolean;
    case ParquetType::kInt32: return kTypeInt32;
    case ParquetType::kInt64: return kTypeInt64;
    case ParquetType::kFloat: return kTypeFloat;
    case ParquetType::kDouble: return kTypeDouble;
    case ParquetType::kString: return kTypeByteArray;
  }
  return kTypeInt32;
}

template <typename T>
void AppendRaw(std::string* out, T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));  // Parquet is little-endian, as is every host we build for
  out->append(bytes, sizeof(T));
}

void AppendVarint(std::string* out, std::uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}

// Levels of bit width 1 in the RLE/bit-packing hybrid, as RLE runs only,
// prefixed by their byte length (data page v1).
std::string EncodeLevels(const std::vector<std::uint8_t>& levels) {
  std::string runs;
  for (std::size_t i = 0; i < levels.size();) {
    std::size_t j = i;
    while (j < levels.size() && levels[j] == levels[i]) ++j;
    AppendVarint(&runs, static_cast<std::uint64_t>(j - i) << 1);
    runs.push_back(static_cast<char>(levels[i]));
    i = j;
  }
  std::string out;
  AppendRaw<std::uint32_t>(&out, static_cast<std::uint32_t>(runs.size()));
  return out + runs;
}

// Thrift compact protocol over a memory buffer.
class Thrift {
 public:
  Thrift() : buffer_(std::make_shared<TMemoryBuffer>()), p_(buffer_) {}
  TCompactProtocolT<TMemoryBuffer>& p() { return p_; }
  void I32(std::int16_t id, std::int32_t v) {
    p_.writeFieldBegin("", apache::thrift::protocol::T_I32, id);
    p_.writeI32(v);
    p_.writeFieldEnd();
  }
  void I64(std::int16_t id, std::int64_t v) {
    p_.writeFieldBegin("", apache::thrift::protocol::T_I64, id);
    p_.writeI64(v);
    p_.writeFieldEnd();
  }
  void String(std::int16_t id, const std::string& v) {
    p_.writeFieldBegin("", apache::thrift::protocol::T_STRING, id);
    p_.writeString(v);
    p_.writeFieldEnd();
  }
  void BeginStruct(std::int16_t id) {
    p_.writeFieldBegin("", apache::thrift::protocol::T_STRUCT, id);
    p_.writeStructBegin("");
  }
  void EndStruct() {
    p_.writeFieldStop();
    p_.writeStructEnd();
    p_.writeFieldEnd();
  }
  void BeginList(std::int16_t id, TType element, std::size_t n) {
    p_.writeFieldBegin("", apache::thrift::protocol::T_LIST, id);
    p_.writeListBegin(element, static_cast<std::uint32_t>(n));
  }
  void EndList() {
    p_.writeListEnd();
    p_.writeFieldEnd();
  }
  // A struct that is an element of a list.
  void BeginElement() { p_.writeStructBegin(""); }
  void EndElement() {
    p_.writeFieldStop();
    p_.writeStructEnd();
  }
  // An empty struct member of a union (LogicalType's STRING, LIST).
  void EmptyStruct(std::int16_t id) {
    BeginStruct(id);
    EndStruct();
  }
  std::string Bytes() { return buffer_->getBufferAsString(); }

 private:
  std::shared_ptr<TMemoryBuffer> buffer_;
  TCompactProtocolT<TMemoryBuffer> p_;
};

const char* TypeName(ParquetType t) {
  switch (t) {
    case ParquetType::kBoolean: return "boolean";
    case ParquetType::kInt32: return "int32";
    case ParquetType::kInt64: return "int64";
    case ParquetType::kFloat: return "float";
    case ParquetType::kDouble: return "double";
    case ParquetType::kString: return "string";
  }
  return "?";
}

}  // namespace

void ParquetColumn::Check(ParquetType type, bool list, int depth) const {
  const int spec_depth = spec_.list ? spec_.depth : 0;
  if (type != spec_.type || list != spec_.list || (list ? depth : 0) != spec_depth) {
    auto kind = [](bool l, int d) {
      return l ? (d > 1 ? "a depth-" + std::to_string(d) + " list of " : std::string("a list of "))
               : std::string();
    };
    throw std::logic_error("parquet: column '" + spec_.name + "' is " +
                           kind(spec_.list, spec_.depth) + TypeName(spec_.type) + ", given " +
                           kind(list, depth) + TypeName(type));
  }
}

void ParquetColumn::EndListRow(std::size_t n) {
  // Repetition level 0 starts a row, 1 continues it; definition level 1 is a
  // present element, 0 an empty list (one level, no value).
  if (n == 0) {
    rep_.push_back(0);
    def_.push_back(0);
  } else {
    rep_.push_back(0);
    rep_.insert(rep_.end(), n - 1, 1);
    def_.insert(def_.end(), n, 1);
  }
  values_ += n;
  ++rows_;
}

void ParquetColumn::AddDoubleTensor(const double* v, const std::vector<std::size_t>& shape) {
  Check(ParquetType::kDouble, true, static_cast<int>(shape.size()));
  std::size_t n = 1;
  for (std::size_t d : shape) {
    if (d == 0) {
      throw std::invalid_argument("parquet: column '" + spec_.name +
                                  "': a nested row needs non-zero dimensions");
    }
    n *= d;
  }
  plain_.append(reinterpret_cast<const char*>(v), n * sizeof(double));
  // Value k's repetition level is 1 + the outermost dimension whose index
  // changed from value k - 1 (0 for the row's first); every value is defined
  // at the maximum level, the depth.
  std::vector<std::size_t> index(shape.size(), 0);
  for (std::size_t k = 0; k < n; ++k) {
    std::uint8_t level = 0;
    if (k > 0) {
      std::size_t d = shape.size() - 1;
      while (++index[d] == shape[d]) index[d--] = 0;
      level = static_cast<std::uint8_t>(d + 1);
    }
    rep_.push_back(level);
    def_.push_back(static_cast<std::uint8_t>(shape.size()));
  }
  values_ += n;
  ++rows_;
}

void ParquetColumn::AddBool(bool v) {
  Check(ParquetType::kBoolean, false);
  bools_.push_back(v ? 1 : 0);
  ++rows_, ++values_;
}
void ParquetColumn::AddInt32(std::int32_t v) {
  Check(ParquetType::kInt32, false);
  AppendRaw(&plain_, v);
  ++rows_, ++values_;
}
void ParquetColumn::AddInt64(std::int64_t v) {
  Check(ParquetType::kInt64, false);
  AppendRaw(&plain_, v);
  ++rows_, ++values_;
}
void ParquetColumn::AddFloat(float v) {
  Check(ParquetType::kFloat, false);
  AppendRaw(&plain_, v);
  ++rows_, ++values_;
}
void ParquetColumn::AddDouble(double v) {
  Check(ParquetType::kDouble, false);
  AppendRaw(&plain_, v);
  ++rows_, ++values_;
}
void ParquetColumn::AddString(const std::string& v) {
  Check(ParquetType::kString, false);
  AppendRaw<std::uint32_t>(&plain_, static_cast<std::uint32_t>(v.size()));
  plain_ += v;
  ++rows_, ++values_;
}
void ParquetColumn::AddFloatList(const float* v, std::size_t n) {
  Check(ParquetType::kFloat, true);
  plain_.append(reinterpret_cast<const char*>(v), n * sizeof(float));
  EndListRow(n);
}
void ParquetColumn::AddDoubleList(const double* v, std::size_t n) {
  Check(ParquetType::kDouble, true);
  plain_.append(reinterpret_cast<const char*>(v), n * sizeof(double));
  EndListRow(n);
}
void ParquetColumn::AddInt64List(const std::int64_t* v, std::size_t n) {
  Check(ParquetType::kInt64, true);
  plain_.append(reinterpret_cast<const char*>(v), n * sizeof(std::int64_t));
  EndListRow(n);
}
void ParquetColumn::AddStringList(const std::vector<std::string>& v) {
  Check(ParquetType::kString, true);
  for (const std::string& s : v) {
    AppendRaw<std::uint32_t>(&plain_, static_cast<std::uint32_t>(s.size()));
    plain_ += s;
  }
  EndListRow(v.size());
}

ParquetFileWriter::ParquetFileWriter(std::string path, std::vector<ParquetColumnSpec> columns)
    : path_(std::move(path)),
      partial_(path_ + "." + std::to_string(::getpid()) + ".part"),
      columns_(std::move(columns)) {
  file_ = std::fopen(partial_.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("parquet: cannot create " + partial_ + ": " + std::strerror(errno));
  }
  Write("PAR1");
}

ParquetFileWriter::~ParquetFileWriter() {
  if (file_ != nullptr) {
    std::fclose(file_);
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);
  }
}

void ParquetFileWriter::Write(const std::string& bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    throw std::runtime_error("parquet: cannot write " + partial_ + ": " + std::strerror(errno));
  }
  offset_ += static_cast<std::int64_t>(bytes.size());
}

std::vector<ParquetColumn> ParquetFileWriter::NewColumns() const {
  std::vector<ParquetColumn> out;
  out.reserve(columns_.size());
  for (const auto& spec : columns_) out.emplace_back(spec);
  return out;
}

void ParquetFileWriter::WriteRowGroup(const std::vector<ParquetColumn>& columns) {
  if (columns.size() != columns_.size()) {
    throw std::invalid_argument("parquet: " + path_ + ": a row group of " +
                                std::to_string(columns.size()) + " columns; the schema has " +
                                std::to_string(columns_.size()));
  }
  RowGroupMeta group;
  group.offset = offset_;
  group.rows = columns.empty() ? 0 : static_cast<std::int64_t>(columns[0].rows());
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const ParquetColumn& column = columns[c];
    if (column.spec().name != columns_[c].name || column.spec().type != columns_[c].type ||
        column.spec().list != columns_[c].list || column.spec().depth != columns_[c].depth) {
      throw std::invalid_argument("parquet: " + path_ + ": column " + std::to_string(c) + " is '" +
                                  column.spec().name + "'; the schema has '" + columns_[c].name +
                                  "' there");
    }
    if (static_cast<std::int64_t>(column.rows()) != group.rows) {
      throw std::invalid_argument("parquet: " + path_ + ": column '" + column.spec().name +
                                  "' has " + std::to_string(column.rows()) + " rows, column '" +
                                  columns[0].spec().name + "' " + std::to_string(group.rows));
    }
    std::string page;
    std::int64_t num_values = static_cast<std::int64_t>(column.values());
    if (column.spec().list) {
      num_values = static_cast<std::int64_t>(column.rep_.size());
      page += EncodeLevels(column.rep_);
      page += EncodeLevels(column.def_);
    }
    if (column.spec().type == ParquetType::kBoolean) {
      std::string packed((column.bools_.size() + 7) / 8, '\0');
      for (std::size_t i = 0; i < column.bools_.size(); ++i) {
        if (column.bools_[i]) packed[i / 8] = static_cast<char>(packed[i / 8] | (1 << (i % 8)));
      }
      page += packed;
    } else {
      page += column.plain_;
    }

    Thrift header;
    header.p().writeStructBegin("PageHeader");
    header.I32(1, kPageData);
    header.I32(2, static_cast<std::int32_t>(page.size()));
    header.I32(3, static_cast<std::int32_t>(page.size()));
    header.BeginStruct(5);  // DataPageHeader
    header.I32(1, static_cast<std::int32_t>(num_values));
    header.I32(2, kEncodingPlain);
    header.I32(3, kEncodingRle);
    header.I32(4, kEncodingRle);
    header.EndStruct();
    header.p().writeFieldStop();
    header.p().writeStructEnd();

    ChunkMeta chunk;
    chunk.offset = offset_;
    chunk.num_values = num_values;
    const std::string header_bytes = header.Bytes();
    Write(header_bytes);
    Write(page);
    chunk.size = static_cast<std::int64_t>(header_bytes.size() + page.size());
    group.bytes += chunk.size;
    group.chunks.push_back(chunk);
  }
  rows_ += group.rows;
  row_groups_.push_back(std::move(group));
}

void ParquetFileWriter::Close(
    const std::vector<std::pair<std::string, std::string>>& key_value_metadata) {
  if (file_ == nullptr) throw std::logic_error("parquet: " + path_ + " closed twice");
  Thrift meta;
  auto& p = meta.p();
  p.writeStructBegin("FileMetaData");
  meta.I32(1, 1);  // version
  // Schema, depth first: the root, then each column (a list column is three
  // elements: the LIST group, its repeated "list" group, the "element"; a
  // nested one repeats the two groups, the inner LIST group named "element").
  std::size_t elements = 1;
  for (const auto& c : columns_) elements += c.list ? 2 * c.depth + 1 : 1;
  meta.BeginList(2, apache::thrift::protocol::T_STRUCT, elements);
  meta.BeginElement();
  meta.String(4, "schema");
  meta.I32(5, static_cast<std::int32_t>(columns_.size()));
  meta.EndElement();
  auto leaf = [&](const ParquetColumnSpec& c, const std::string& name) {
    meta.BeginElement();
    meta.I32(1, PhysicalType(c.type));
    meta.I32(3, kRequired);
    meta.String(4, name);
    if (c.type == ParquetType::kString) {
      meta.I32(6, kConvertedUtf8);
      meta.BeginStruct(10);
      meta.EmptyStruct(kLogicalString);
      meta.EndStruct();
    }
    meta.EndElement();
  };
  for (const auto& c : columns_) {
    if (!c.list) {
      leaf(c, c.name);
      continue;
    }
    for (int level = 0; level < c.depth; ++level) {
      meta.BeginElement();
      meta.I32(3, kRequired);
      meta.String(4, level == 0 ? c.name : "element");
      meta.I32(5, 1);
      meta.I32(6, kConvertedList);
      meta.BeginStruct(10);
      meta.EmptyStruct(kLogicalList);
      meta.EndStruct();
      meta.EndElement();
      meta.BeginElement();
      meta.I32(3, kRepeated);
      meta.String(4, "list");
      meta.I32(5, 1);
      meta.EndElement();
    }
    leaf(c, "element");
  }
  meta.EndList();
  meta.I64(3, rows_);
  meta.BeginList(4, apache::thrift::protocol::T_STRUCT, row_groups_.size());
  for (std::size_t g = 0; g < row_groups_.size(); ++g) {
    const RowGroupMeta& group = row_groups_[g];
    meta.BeginElement();  // RowGroup
    meta.BeginList(1, apache::thrift::protocol::T_STRUCT, group.chunks.size());
    for (std::size_t c = 0; c < group.chunks.size(); ++c) {
      const ChunkMeta& chunk = group.chunks[c];
      const ParquetColumnSpec& spec = columns_[c];
      meta.BeginElement();  // ColumnChunk
      meta.I64(2, chunk.offset);
      meta.BeginStruct(3);  // ColumnMetaData
      meta.I32(1, PhysicalType(spec.type));
      meta.BeginList(2, apache::thrift::protocol::T_I32, spec.list ? 2 : 1);
      p.writeI32(kEncodingPlain);
      if (spec.list) p.writeI32(kEncodingRle);
      meta.EndList();
      meta.BeginList(3, apache::thrift::protocol::T_STRING, spec.list ? 2 * spec.depth + 1 : 1);
      p.writeString(spec.name);
      for (int level = 0; spec.list && level < spec.depth; ++level) {
        p.writeString("list");
        p.writeString("element");
      }
      meta.EndList();
      meta.I32(4, kCodecUncompressed);
      meta.I64(5, chunk.num_values);
      meta.I64(6, chunk.size);
      meta.I64(7, chunk.size);
      meta.I64(9, chunk.offset);
      meta.EndStruct();
      meta.EndElement();
    }
    meta.EndList();
    meta.I64(2, group.bytes);
    meta.I64(3, group.rows);
    meta.I64(5, group.offset);
    meta.I64(6, group.bytes);
    p.writeFieldBegin("", apache::thrift::protocol::T_I16, 7);
    p.writeI16(static_cast<std::int16_t>(g));
    p.writeFieldEnd();
    meta.EndElement();
  }
  meta.EndList();
  if (!key_value_metadata.empty()) {
    meta.BeginList(5, apache::thrift::protocol::T_STRUCT, key_value_metadata.size());
    for (const auto& [key, value] : key_value_metadata) {
      meta.BeginElement();
      meta.String(1, key);
      meta.String(2, value);
      meta.EndElement();
    }
    meta.EndList();
  }
  meta.String(6, "wiser export (parquet-format PLAIN writer)");
  p.writeFieldStop();
  p.writeStructEnd();

  const std::string footer = meta.Bytes();
  Write(footer);
  std::string tail;
  AppendRaw<std::uint32_t>(&tail, static_cast<std::uint32_t>(footer.size()));
  tail += "PAR1";
  Write(tail);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!closed) {
    std::filesystem::remove(partial_);
    throw std::runtime_error("parquet: cannot close " + partial_ + ": " + std::strerror(errno));
  }
  std::error_code error;
  std::filesystem::rename(partial_, path_, error);
  if (error) {
    std::filesystem::remove(partial_);
    throw std::runtime_error("parquet: cannot rename " + partial_ + " to " + path_ + ": " +
                             error.message());
  }
}

}  // namespace wiser::datasets
