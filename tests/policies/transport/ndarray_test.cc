#include "policies/transport/ndarray.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace wiser::transport {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

template <typename T>
std::string RawBytes(const std::vector<T>& values) {
  std::string out(values.size() * sizeof(T), '\0');
  if (!values.empty()) std::memcpy(out.data(), values.data(), out.size());
  return out;
}

NdArray Make(std::string dtype, std::vector<std::int64_t> shape, std::string data) {
  NdArray array;
  array.dtype = std::move(dtype);
  array.shape = std::move(shape);
  array.data = std::move(data);
  return array;
}

// An openpi array map with the given fields (any of which may be wrong).
Value ArrayMap(Value data, Value dtype, Value shape) {
  return Value::Map({{Value::Bin("__ndarray__"), Value::Bool(true)},
                     {Value::Bin("data"), std::move(data)},
                     {Value::Bin("dtype"), std::move(dtype)},
                     {Value::Bin("shape"), std::move(shape)}});
}

std::string DecodeMessage(const Value& v) {
  try {
    DecodeNdArray(v);
  } catch (const DecodeError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(NdArrayTest, EncodesTheDocumentedByteExample) {
  // docs/policies.md, "Wire format": {"a": float32[2]} is
  // 81 a1 61 84 c4 0b "__ndarray__" c3 c4 04 "data" c4 08 <8 bytes>
  // c4 05 "dtype" a3 "<f4" c4 05 "shape" 91 02
  Value doc = Value::Map({});
  doc.Set("a", EncodeNdArray(Make("<f4", {2}, RawBytes<float>({1.0f, 2.0f}))));
  const std::string expected = std::string(
                                   "\x81\xa1"
                                   "a"
                                   "\x84",
                                   4) +
                               "\xc4\x0b"
                               "__ndarray__"
                               "\xc3"
                               "\xc4\x04"
                               "data"
                               "\xc4\x08" +
                               RawBytes<float>({1.0f, 2.0f}) +
                               "\xc4\x05"
                               "dtype"
                               "\xa3"
                               "<f4" +
                               "\xc4\x05"
                               "shape"
                               "\x91\x02";
  EXPECT_EQ(Pack(doc), expected);
}

TEST(NdArrayTest, RoundTripsAndCanonicalizesDtype) {
  const std::string data = RawBytes<float>({1, 2, 3, 4, 5, 6});
  const NdArray back = DecodeNdArray(Unpack(Pack(EncodeNdArray(Make("=f4", {2, 3}, data)))));
  EXPECT_EQ(back.dtype, "<f4");
  EXPECT_THAT(back.shape, ElementsAre(2, 3));
  EXPECT_EQ(back.data, data);
  EXPECT_EQ(back.size(), 6u);
  EXPECT_EQ(DecodeNdArray(EncodeNdArray(Make("<u1", {1}, "x"))).dtype, "|u1");
  EXPECT_EQ(DecodeNdArray(EncodeNdArray(Make(">b1", {1}, "\x01"))).dtype, "|b1");
}

TEST(NdArrayTest, EncodedKeysAreBinInOpenpiOrder) {
  const Value v = EncodeNdArray(Make("|u1", {3}, "abc"));
  const auto& entries = v.as_map();
  ASSERT_EQ(entries.size(), 4u);
  EXPECT_EQ(entries[0].first, Value::Bin("__ndarray__"));
  EXPECT_EQ(entries[0].second, Value::Bool(true));
  EXPECT_EQ(entries[1].first, Value::Bin("data"));
  EXPECT_EQ(entries[2].first, Value::Bin("dtype"));
  EXPECT_EQ(entries[2].second, Value::Str("|u1"));
  EXPECT_EQ(entries[3].first, Value::Bin("shape"));
  EXPECT_EQ(entries[3].second, Value::Array({Value::Int(3)}));
  EXPECT_TRUE(IsNdArray(v));
}

TEST(NdArrayTest, StrKeyedArraysAreAcceptedToo) {
  Value v = Value::Map({});
  v.Set("__ndarray__", Value::Bool(true))
      .Set("data", Value::Bin("ab"))
      .Set("dtype", Value::Str("<i2"))
      .Set("shape", Value::Array({Value::Int(1)}));
  EXPECT_TRUE(IsNdArray(v));
  EXPECT_EQ(DecodeNdArray(v).dtype, "<i2");
  EXPECT_FALSE(IsNdArray(Value::Map({})));
  EXPECT_FALSE(IsNdArray(Value::Str("__ndarray__")));
}

TEST(NdArrayTest, ZeroDimensionalAndEmptyArrays) {
  const NdArray scalar = DecodeNdArray(EncodeNdArray(Make("<f8", {}, RawBytes<double>({4.5}))));
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(scalar.size(), 1u);
  EXPECT_THAT(NdArrayToDoubles(scalar), ElementsAre(4.5));
  const NdArray empty = DecodeNdArray(EncodeNdArray(Make("<f4", {0, 3}, "")));
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_TRUE(NdArrayToDoubles(empty).empty());
}

TEST(NdArrayTest, DataSizeMismatch) {
  EXPECT_EQ(DecodeMessage(ArrayMap(Value::Bin(std::string(12, '\0')), Value::Str("<f4"),
                                   Value::Array({Value::Int(2), Value::Int(3)}))),
            "ndarray: data has 12 bytes, shape [2, 3] of <f4 needs 24");
}

TEST(NdArrayTest, UnknownDtypeListsTheSupportedOnes) {
  EXPECT_EQ(DecodeMessage(ArrayMap(Value::Bin(""), Value::Str("<c8"), Value::Array({}))),
            "ndarray: unknown dtype '<c8'; supported: |b1 |u1 |i1 <u2 <i2 <u4 <i4 <u8 <i8 <f2 "
            "<f4 <f8 ('=' is accepted for '<')");
  EXPECT_THAT(DecodeMessage(ArrayMap(Value::Bin(""), Value::Str("float32"), Value::Array({}))),
              HasSubstr("unknown dtype 'float32'"));
  EXPECT_THAT(DecodeMessage(ArrayMap(Value::Bin(""), Value::Str("<U5"), Value::Array({}))),
              HasSubstr("unknown dtype '<U5'"));
}

TEST(NdArrayTest, BigEndianIsRejected) {
  EXPECT_EQ(
      DecodeMessage(ArrayMap(Value::Bin("abcd"), Value::Str(">f4"), Value::Array({Value::Int(1)}))),
      "ndarray: big-endian dtype '>f4' is not supported; send little-endian '<f4'");
  EXPECT_EQ(
      DecodeMessage(ArrayMap(Value::Bin("abcd"), Value::Str("|f4"), Value::Array({Value::Int(1)}))),
      "ndarray: dtype '|f4': '|' (no byte order) is only valid for 1-byte types; use '<f4'");
}

TEST(NdArrayTest, NegativeShape) {
  EXPECT_EQ(DecodeMessage(ArrayMap(Value::Bin(""), Value::Str("<f4"),
                                   Value::Array({Value::Int(2), Value::Int(-1)}))),
            "ndarray: negative dimension -1 in shape [2, -1]");
}

TEST(NdArrayTest, OverflowingShape) {
  const std::int64_t big = std::int64_t{1} << 40;
  EXPECT_EQ(DecodeMessage(ArrayMap(Value::Bin(""), Value::Str("<f8"),
                                   Value::Array({Value::Int(big), Value::Int(big)}))),
            "ndarray: shape [1099511627776, 1099511627776] of <f8 is too large");
}

TEST(NdArrayTest, WrongFieldTypesAndMissingKeys) {
  EXPECT_EQ(DecodeMessage(Value::Str("x")), "ndarray: expected a map, got str");
  EXPECT_EQ(DecodeMessage(Value::Map({{Value::Bin("__ndarray__"), Value::Bool(true)},
                                      {Value::Bin("data"), Value::Bin("")},
                                      {Value::Bin("dtype"), Value::Str("<f4")}})),
            "ndarray: missing key 'shape'");
  EXPECT_EQ(DecodeMessage(ArrayMap(Value::Str("ab"), Value::Str("|u1"), Value::Array({}))),
            "ndarray: 'data' must be bin, got str");
  EXPECT_EQ(DecodeMessage(ArrayMap(Value::Bin("ab"), Value::Bin("|u1"), Value::Array({}))),
            "ndarray: 'dtype' must be str, got bin");
  EXPECT_EQ(DecodeMessage(ArrayMap(Value::Bin("ab"), Value::Str("|u1"), Value::Int(2))),
            "ndarray: 'shape' must be an array of ints, got int");
  EXPECT_EQ(
      DecodeMessage(ArrayMap(Value::Bin("ab"), Value::Str("|u1"), Value::Array({Value::Float(2)}))),
      "ndarray: shape element 0 must be int, got 2");
}

TEST(NdArrayTest, EncodeValidatesToo) {
  EXPECT_THROW(EncodeNdArray(Make("<f4", {2}, "abc")), std::invalid_argument);
  EXPECT_THROW(EncodeNdArray(Make(">i4", {1}, "abcd")), std::invalid_argument);
  EXPECT_THROW(EncodeNdArray(Make("<f4", {-1}, "")), std::invalid_argument);
}

TEST(NdArrayTest, DtypeItemSize) {
  EXPECT_EQ(DtypeItemSize("|b1"), 1u);
  EXPECT_EQ(DtypeItemSize("|u1"), 1u);
  EXPECT_EQ(DtypeItemSize("<i2"), 2u);
  EXPECT_EQ(DtypeItemSize("=u4"), 4u);
  EXPECT_EQ(DtypeItemSize("<f8"), 8u);
  EXPECT_EQ(DtypeItemSize("<f2"), 2u);
  EXPECT_THROW(DtypeItemSize("<f16"), DecodeError);
  EXPECT_THROW(DtypeItemSize("<i3"), DecodeError);
  EXPECT_THROW(DtypeItemSize(""), DecodeError);
}

TEST(NdArrayTest, ToDoublesForEveryNumericDtype) {
  EXPECT_THAT(NdArrayToDoubles(Make("|u1", {2}, RawBytes<std::uint8_t>({0, 255}))),
              ElementsAre(0, 255));
  EXPECT_THAT(NdArrayToDoubles(Make("|i1", {2}, RawBytes<std::int8_t>({-128, 127}))),
              ElementsAre(-128, 127));
  EXPECT_THAT(NdArrayToDoubles(Make("<u2", {1}, RawBytes<std::uint16_t>({65535}))),
              ElementsAre(65535));
  EXPECT_THAT(NdArrayToDoubles(Make("<i2", {1}, RawBytes<std::int16_t>({-32768}))),
              ElementsAre(-32768));
  EXPECT_THAT(NdArrayToDoubles(Make("<u4", {1}, RawBytes<std::uint32_t>({4294967295u}))),
              ElementsAre(4294967295.0));
  EXPECT_THAT(NdArrayToDoubles(Make("<i4", {1}, RawBytes<std::int32_t>({-7}))), ElementsAre(-7));
  EXPECT_THAT(NdArrayToDoubles(Make("<u8", {1}, RawBytes<std::uint64_t>({1ull << 53}))),
              ElementsAre(9007199254740992.0));
  EXPECT_THAT(NdArrayToDoubles(Make("<i8", {1}, RawBytes<std::int64_t>({-5}))), ElementsAre(-5));
  EXPECT_THAT(NdArrayToDoubles(Make("<f4", {2}, RawBytes<float>({0.25f, -3.5f}))),
              ElementsAre(0.25, -3.5));
  EXPECT_THAT(NdArrayToDoubles(Make("<f8", {1}, RawBytes<double>({0.1}))), ElementsAre(0.1));
  // float16: 1.5, -2, 65504 (largest), 2^-24 (smallest subnormal), +inf.
  const std::vector<double> halves = NdArrayToDoubles(
      Make("<f2", {5}, RawBytes<std::uint16_t>({0x3e00, 0xc000, 0x7bff, 0x0001, 0x7c00})));
  EXPECT_THAT(halves, ElementsAre(1.5, -2.0, 65504.0, 5.9604644775390625e-08,
                                  std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(std::isnan(NdArrayToDoubles(Make("<f2", {1}, RawBytes<std::uint16_t>({0x7e00})))[0]));
}

TEST(NdArrayTest, ToDoublesRejectsBool) {
  try {
    NdArrayToDoubles(Make("|b1", {1}, "\x01"));
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_STREQ(e.what(), "ndarray: dtype |b1 is not numeric");
  }
}

TEST(NpGenericTest, DecodesScalars) {
  auto generic = [](Value data, const char* dtype) {
    return Value::Map({{Value::Bin("__npgeneric__"), Value::Bool(true)},
                       {Value::Bin("data"), std::move(data)},
                       {Value::Bin("dtype"), Value::Str(dtype)}});
  };
  EXPECT_TRUE(IsNpGeneric(generic(Value::Int(1), "<i8")));
  EXPECT_FALSE(IsNpGeneric(EncodeNdArray(Make("|u1", {1}, "x"))));
  EXPECT_EQ(DecodeNpGeneric(generic(Value::Int(7), "<i8")), Value::Int(7));
  EXPECT_EQ(DecodeNpGeneric(generic(Value::Float(3.0), "<i4")), Value::Int(3));
  EXPECT_EQ(DecodeNpGeneric(generic(Value::Float(0.5), "<f4")), Value::Float(0.5));
  EXPECT_EQ(DecodeNpGeneric(generic(Value::Int(2), "<f8")), Value::Float(2.0));
  EXPECT_EQ(DecodeNpGeneric(generic(Value::Bool(true), "|b1")), Value::Bool(true));
  try {
    DecodeNpGeneric(generic(Value::Str("x"), "<f4"));
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_STREQ(e.what(), "npgeneric: data \"x\" does not match dtype <f4");
  }
  try {
    DecodeNpGeneric(generic(Value::Str("abc"), "<U3"));
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_THAT(e.what(), HasSubstr("npgeneric: unknown dtype '<U3'"));
  }
  try {
    DecodeNpGeneric(Value::Map({{Value::Bin("__npgeneric__"), Value::Bool(true)}}));
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_STREQ(e.what(), "npgeneric: missing key 'data'");
  }
}

}  // namespace
}  // namespace wiser::transport
