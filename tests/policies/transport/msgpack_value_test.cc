#include "policies/transport/msgpack_value.h"

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace wiser::transport {
namespace {

using ::testing::HasSubstr;

std::string Bytes(std::initializer_list<int> bytes) {
  std::string out;
  for (int b : bytes) out.push_back(static_cast<char>(b));
  return out;
}

std::string Hex(const std::string& bytes) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  for (unsigned char c : bytes) {
    if (!out.empty()) out += ' ';
    out += kDigits[c >> 4];
    out += kDigits[c & 15];
  }
  return out;
}

// The message of the DecodeError that Unpack throws for `bytes`.
std::string UnpackError(const std::string& bytes, const UnpackLimits& limits = {}) {
  try {
    Unpack(bytes, limits);
  } catch (const DecodeError& e) {
    return e.what();
  }
  return "(no error)";
}

void ExpectRoundTrip(const Value& v) {
  const std::string packed = Pack(v);
  const Value back = Unpack(packed);
  EXPECT_EQ(back, v) << v.DebugString() << " came back as " << back.DebugString();
  EXPECT_EQ(Pack(back), packed) << v.DebugString();
}

TEST(ValueTest, DefaultIsNil) {
  EXPECT_TRUE(Value().is_nil());
  EXPECT_EQ(Value().type(), Value::Type::kNil);
  EXPECT_EQ(Value(), Value::Nil());
}

TEST(ValueTest, TypeNames) {
  EXPECT_STREQ(Value::TypeName(Value::Type::kNil), "nil");
  EXPECT_STREQ(Value::TypeName(Value::Type::kBool), "bool");
  EXPECT_STREQ(Value::TypeName(Value::Type::kInt), "int");
  EXPECT_STREQ(Value::TypeName(Value::Type::kFloat), "float");
  EXPECT_STREQ(Value::TypeName(Value::Type::kStr), "str");
  EXPECT_STREQ(Value::TypeName(Value::Type::kBin), "bin");
  EXPECT_STREQ(Value::TypeName(Value::Type::kArray), "array");
  EXPECT_STREQ(Value::TypeName(Value::Type::kMap), "map");
  EXPECT_EQ(Value::Bin("x").TypeName(), "bin");
}

TEST(ValueTest, AccessorsThrowNamingExpectedAndActualType) {
  const Value map = Value::Map({});
  try {
    map.as_str();
    FAIL() << "as_str on a map did not throw";
  } catch (const DecodeError& e) {
    EXPECT_STREQ(e.what(), "expected str, got map");
  }
  EXPECT_THROW(Value::Str("a").as_bin(), DecodeError);
  EXPECT_THROW(Value::Bin("a").as_str(), DecodeError);
  EXPECT_THROW(Value::Int(1).as_bool(), DecodeError);
  EXPECT_THROW(Value::Float(1).as_int(), DecodeError);
  EXPECT_THROW(Value::Nil().as_array(), DecodeError);
  EXPECT_THROW(Value::Array({}).as_map(), DecodeError);
  try {
    Value::Str("1").as_number();
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_STREQ(e.what(), "expected int or float, got str");
  }
}

TEST(ValueTest, NumbersAndTheirWidths) {
  EXPECT_EQ(Value::Int(-3).as_number(), -3.0);
  EXPECT_EQ(Value::Float(2.5).as_number(), 2.5);
  EXPECT_EQ(Value::Float32(0.1f).as_number(), static_cast<double>(0.1f));
  EXPECT_TRUE(Value::Float32(1).is_float32());
  EXPECT_FALSE(Value::Float(1).is_float32());
  EXPECT_NE(Value::Float32(1), Value::Float(1));  // the width is part of the value

  const Value small = Value::UInt(5);
  EXPECT_TRUE(small.is_int());
  EXPECT_FALSE(small.is_uint64());
  EXPECT_EQ(small, Value::Int(5));
  EXPECT_EQ(small.as_int(), 5);

  const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  const Value big = Value::UInt(max);
  EXPECT_TRUE(big.is_int());
  EXPECT_TRUE(big.is_uint64());
  EXPECT_EQ(big.as_uint64(), max);
  try {
    big.as_int();
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_STREQ(e.what(), "int 18446744073709551615 does not fit int64");
  }
  try {
    Value::Int(-1).as_uint64();
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_STREQ(e.what(), "expected a non-negative int, got -1");
  }
}

TEST(ValueTest, FindMatchesStrAndBinKeys) {
  const Value map = Value::Map({{Value::Str("prompt"), Value::Str("hi")},
                                {Value::Bin("data"), Value::Int(1)},
                                {Value::Int(7), Value::Bool(true)}});
  ASSERT_NE(map.Find("prompt"), nullptr);
  EXPECT_EQ(map.Find("prompt")->as_str(), "hi");
  ASSERT_NE(map.Find("data"), nullptr);
  EXPECT_EQ(map.Find("data")->as_int(), 1);
  EXPECT_EQ(map.Find("7"), nullptr);  // an int key is not text
  EXPECT_EQ(map.Find("missing"), nullptr);
  EXPECT_EQ(Value::Str("prompt").Find("prompt"), nullptr);  // not a map
}

TEST(ValueTest, FindReturnsTheFirstOfDuplicateKeys) {
  const Value map =
      Value::Map({{Value::Str("k"), Value::Int(1)}, {Value::Bin("k"), Value::Int(2)}});
  EXPECT_EQ(map.Find("k")->as_int(), 1);
}

TEST(ValueTest, SetAppendsStrKeysInOrderAndChains) {
  Value map = Value::Map({});
  map.Set("b", Value::Int(1)).Set("a", Value::Int(2)).Set("b", Value::Int(3));
  const auto& entries = map.as_map();
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries[0].first, Value::Str("b"));
  EXPECT_EQ(entries[1].first, Value::Str("a"));
  EXPECT_EQ(entries[2].second, Value::Int(3));
  EXPECT_EQ(map.Find("b")->as_int(), 1);
}

TEST(ValueTest, SetOnANonMapThrows) {
  Value array = Value::Array({});
  try {
    array.Set("k", Value());
    FAIL();
  } catch (const std::logic_error& e) {
    EXPECT_STREQ(e.what(), "Value::Set(\"k\"): not a map but array");
  }
}

TEST(ValueTest, DebugString) {
  Value v = Value::Map({});
  v.Set("a", Value::Array({Value::Int(1), Value::Float(0.5), Value::Nil(), Value::Bool(false)}))
      .Set("b", Value::Bin(std::string(10, 'x')));
  v.mutable_map().emplace_back(Value::Bin("k"), Value::Float32(1.5f));
  EXPECT_EQ(v.DebugString(), "{\"a\": [1, 0.5, nil, false], \"b\": bin[10], b\"k\": 1.5f}");
}

TEST(PackTest, RoundTripsEveryType) {
  ExpectRoundTrip(Value::Nil());
  ExpectRoundTrip(Value::Bool(true));
  ExpectRoundTrip(Value::Bool(false));
  for (const std::int64_t i : std::vector<std::int64_t>{0,
                                                        1,
                                                        127,
                                                        128,
                                                        255,
                                                        256,
                                                        65535,
                                                        65536,
                                                        4294967295LL,
                                                        4294967296LL,
                                                        std::numeric_limits<std::int64_t>::max(),
                                                        -1,
                                                        -32,
                                                        -33,
                                                        -128,
                                                        -129,
                                                        -32768,
                                                        -32769,
                                                        -2147483648LL,
                                                        -2147483649LL,
                                                        std::numeric_limits<std::int64_t>::min()}) {
    ExpectRoundTrip(Value::Int(i));
  }
  ExpectRoundTrip(Value::UInt(std::numeric_limits<std::uint64_t>::max()));
  ExpectRoundTrip(Value::UInt(std::uint64_t{1} << 63));
  ExpectRoundTrip(Value::Float(0.1));
  ExpectRoundTrip(Value::Float(1.0));  // integral floats stay floats
  ExpectRoundTrip(Value::Float(-0.0));
  ExpectRoundTrip(Value::Float32(2.0f));
  ExpectRoundTrip(Value::Float(-1e300));
  ExpectRoundTrip(Value::Float(std::numeric_limits<double>::infinity()));
  ExpectRoundTrip(Value::Float32(0.1f));
  ExpectRoundTrip(Value::Float32(-3.5f));
  for (const std::size_t n : {0, 1, 31, 32, 255, 256, 65535, 65536}) {
    ExpectRoundTrip(Value::Str(std::string(n, 's')));
    ExpectRoundTrip(Value::Bin(std::string(n, '\0')));
  }
  std::string all_bytes;
  for (int b = 0; b < 256; ++b) all_bytes.push_back(static_cast<char>(b));
  ExpectRoundTrip(Value::Bin(all_bytes));
  ExpectRoundTrip(Value::Str("caf\xc3\xa9"));
  ExpectRoundTrip(Value::Array({}));
  ExpectRoundTrip(Value::Map({}));
  std::vector<Value> many;
  for (int i = 0; i < 70000; ++i) many.push_back(Value::Int(i % 300));
  ExpectRoundTrip(Value::Array(many));  // array32
  std::vector<std::pair<Value, Value>> entries;
  for (int i = 0; i < 20; ++i) entries.emplace_back(Value::Int(i), Value::Str("v"));
  ExpectRoundTrip(Value::Map(entries));  // map16, int keys
  Value nested = Value::Map({});
  nested
      .Set("list", Value::Array({Value::Map({{Value::Bin("k"), Value::Array({Value::Nil()})}}),
                                 Value::Str("x")}))
      .Set("neg", Value::Int(-5));
  ExpectRoundTrip(nested);
}

TEST(PackTest, UsesTheShortestEncodingsLikePython) {
  EXPECT_EQ(Hex(Pack(Value::Nil())), "c0");
  EXPECT_EQ(Hex(Pack(Value::Bool(true))), "c3");
  EXPECT_EQ(Hex(Pack(Value::Int(5))), "05");
  EXPECT_EQ(Hex(Pack(Value::Int(-1))), "ff");
  EXPECT_EQ(Hex(Pack(Value::Int(-33))), "d0 df");
  EXPECT_EQ(Hex(Pack(Value::Int(200))), "cc c8");
  EXPECT_EQ(Hex(Pack(Value::Int(1000))), "cd 03 e8");
  EXPECT_EQ(Hex(Pack(Value::UInt(std::numeric_limits<std::uint64_t>::max()))),
            "cf ff ff ff ff ff ff ff ff");
  EXPECT_EQ(Hex(Pack(Value::Float32(1.0f))), "ca 3f 80 00 00");
  EXPECT_EQ(Hex(Pack(Value::Float(1.0))), "cb 3f f0 00 00 00 00 00 00");
  EXPECT_EQ(Hex(Pack(Value::Str("ab"))), "a2 61 62");
  EXPECT_EQ(Hex(Pack(Value::Str(std::string(40, 'a')))).substr(0, 5), "d9 28");
  EXPECT_EQ(Hex(Pack(Value::Bin("ab"))), "c4 02 61 62");
  EXPECT_EQ(Hex(Pack(Value::Array({Value::Int(1)}))), "91 01");
  EXPECT_EQ(Hex(Pack(Value::Map({{Value::Str("a"), Value::Nil()}}))), "81 a1 61 c0");
}

TEST(UnpackTest, EmptyInput) { EXPECT_EQ(UnpackError(""), "msgpack: empty input"); }

TEST(UnpackTest, TruncatedDocumentsNameTheOffset) {
  // An array of 2 that holds 1 element.
  EXPECT_EQ(UnpackError(Bytes({0x92, 0x01})), "msgpack: document truncated at byte 2 of 2");
  // bin8 of 8 bytes with 3 present: the body starts at byte 2.
  EXPECT_EQ(UnpackError(Bytes({0xc4, 0x08, 1, 2, 3})),
            "msgpack: document truncated at byte 2 of 5");
  // uint16 missing its second byte.
  EXPECT_EQ(UnpackError(Bytes({0xcd, 0x01})), "msgpack: document truncated at byte 1 of 2");
  // Every proper prefix of a real document is truncated.
  Value doc = Value::Map({});
  doc.Set("a", Value::Array({Value::Float32(1), Value::Str("xyz"), Value::Bin("\x01\x02")}))
      .Set("b", Value::Int(100000));
  const std::string packed = Pack(doc);
  for (std::size_t n = 1; n < packed.size(); ++n) {
    const std::string error = UnpackError(packed.substr(0, n));
    EXPECT_THAT(error, HasSubstr("msgpack: document truncated at byte "));
    EXPECT_THAT(error, HasSubstr(" of " + std::to_string(n))) << n;
  }
}

TEST(UnpackTest, TrailingBytes) {
  EXPECT_EQ(UnpackError(Bytes({0x01, 0x02, 0x03})),
            "msgpack: 2 trailing bytes after the document (it ends at byte 1 of 3)");
  EXPECT_EQ(UnpackError(Bytes({0x90, 0xc0})),
            "msgpack: 1 trailing byte after the document (it ends at byte 1 of 2)");
}

TEST(UnpackTest, InvalidByte) {
  EXPECT_EQ(UnpackError(Bytes({0x92, 0x01, 0xc1})), "msgpack: invalid byte 0xc1 at byte 2 of 3");
}

TEST(UnpackTest, ExtTypesAreRejected) {
  EXPECT_EQ(UnpackError(Bytes({0xd4, 0x05, 0x00})),
            "msgpack: ext type 5 is not supported (openpi peers send none)");
  // The msgpack timestamp extension (type -1), inside a map.
  EXPECT_THAT(UnpackError(Bytes({0x81, 0xa1, 0x74, 0xd6, 0xff, 0, 0, 0, 1})),
              HasSubstr("ext type -1 is not supported"));
}

TEST(UnpackTest, DepthLimit) {
  auto nested = [](int levels) {
    std::string bytes(static_cast<std::size_t>(levels), static_cast<char>(0x91));
    return bytes + Bytes({0x01});
  };
  EXPECT_EQ(Unpack(nested(32)).type(), Value::Type::kArray);  // the default max_depth
  EXPECT_EQ(UnpackError(nested(33)), "msgpack: nesting depth 33 exceeds max_depth 32");
  UnpackLimits limits;
  limits.max_depth = 2;
  EXPECT_NO_THROW(Unpack(Bytes({0x81, 0xa1, 0x61, 0x91, 0x01}), limits));  // {"a": [1]}
  EXPECT_EQ(UnpackError(Bytes({0x91, 0x91, 0x91, 0x01}), limits),
            "msgpack: nesting depth 3 exceeds max_depth 2");
  limits.max_depth = 0;
  EXPECT_EQ(Unpack(Bytes({0x07}), limits), Value::Int(7));
  EXPECT_EQ(UnpackError(Bytes({0x90}), limits), "msgpack: nesting depth 1 exceeds max_depth 0");
}

TEST(UnpackTest, ContainerAndSizeLimits) {
  UnpackLimits limits;
  limits.max_container = 2;
  EXPECT_NO_THROW(Unpack(Bytes({0x92, 0x01, 0x02}), limits));
  EXPECT_EQ(UnpackError(Bytes({0x93, 0x01, 0x02, 0x03}), limits),
            "msgpack: array of 3 elements exceeds max_container 2");
  EXPECT_EQ(UnpackError(Bytes({0x83, 1, 1, 2, 2, 3, 3}), limits),
            "msgpack: map of 3 entries exceeds max_container 2");
  limits = UnpackLimits();
  limits.max_bytes = 4;
  EXPECT_EQ(UnpackError(Bytes({0x94, 1, 2, 3, 4}), limits),
            "msgpack: document of 5 bytes exceeds max_bytes 4");
  // Declared lengths far beyond the input are caught before any allocation.
  EXPECT_EQ(UnpackError(Bytes({0xdd, 0xff, 0xff, 0xff, 0xff})),
            "msgpack: array of 4294967295 elements exceeds max_container 1048576");
  EXPECT_EQ(UnpackError(Bytes({0xc6, 0xff, 0xff, 0xff, 0xff, 0x00})),
            "msgpack: document truncated at byte 5 of 6");
}

TEST(UnpackTest, NestedHugeDeclaredContainersStayCheap) {
  // 32 nested arrays each declaring 2^20 elements, in 160 bytes: must be
  // reported as truncated without reserving 32 million elements.
  std::string bytes;
  for (int i = 0; i < 32; ++i) bytes += Bytes({0xdd, 0x00, 0x10, 0x00, 0x00});
  EXPECT_EQ(UnpackError(bytes), "msgpack: document truncated at byte 160 of 160");
}

TEST(UnpackTest, CorruptedDocumentsNeverCrash) {
  Value doc = Value::Map({});
  doc.Set("image", Value::Bin(std::string(300, '\x07')))
      .Set("state", Value::Array({Value::Float32(1), Value::Float(2), Value::Int(-3)}))
      .Set("nested",
           Value::Map({{Value::Bin("k"), Value::Array({Value::Nil(), Value::Str("s")})}}));
  const std::string packed = Pack(doc);
  std::mt19937 rng(12345);  // fixed seed: the same corruptions every run
  int decoded = 0;
  int rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string bytes = packed;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) {
      bytes[rng() % bytes.size()] = static_cast<char>(rng() % 256);
    }
    if (rng() % 3 == 0) bytes.resize(rng() % bytes.size() + 1);
    try {
      Unpack(bytes);
      ++decoded;
    } catch (const DecodeError&) {
      ++rejected;
    }
  }
  EXPECT_EQ(decoded + rejected, 3000);
  EXPECT_GT(rejected, 0);
}

}  // namespace
}  // namespace wiser::transport
