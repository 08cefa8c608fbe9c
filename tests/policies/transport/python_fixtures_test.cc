// Interop with the real Python msgpack: make_fixtures.py (a CTest fixture) packs
// documents the openpi way; these tests decode them, and rebuild some with our
// API to compare bytes. PythonInteropTest writes a document that
// check_cpp_output.py then decodes with numpy.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "policies/transport/msgpack_value.h"
#include "policies/transport/ndarray.h"

namespace wiser::transport {
namespace {

using ::testing::ElementsAre;
using ::testing::ElementsAreArray;

std::string FixtureDir() {
  const char* dir = std::getenv("WISER_TRANSPORT_FIXTURES");
  return dir != nullptr ? dir : WISER_TRANSPORT_FIXTURES_DIR;
}

std::string ReadFixture(const std::string& name) {
  const std::string path = FixtureDir() + "/" + name + ".msgpack";
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ADD_FAILURE() << "cannot read " << path
                  << "; run through ctest (transport_make_fixtures makes it)";
    return {};
  }
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

template <typename T>
std::string RawBytes(const std::vector<T>& values) {
  std::string out(values.size() * sizeof(T), '\0');
  if (!values.empty()) std::memcpy(out.data(), values.data(), out.size());
  return out;
}

std::vector<std::string> Keys(const Value& map) {
  std::vector<std::string> keys;
  for (const auto& [key, value] : map.as_map()) keys.push_back(key.as_str());
  return keys;
}

NdArray Field(const Value& doc, const char* key) {
  const Value* v = doc.Find(key);
  EXPECT_NE(v, nullptr) << key;
  if (v == nullptr) return {};
  EXPECT_TRUE(IsNdArray(*v)) << key;
  return DecodeNdArray(*v);
}

std::string ImageBytes(int n, int mul, int add) {
  std::string out;
  for (int i = 0; i < n; ++i) out.push_back(static_cast<char>((i * mul + add) % 256));
  return out;
}

const std::vector<float> kState = {0.5f, -1.25f, 3.0f, 0.0f, 1e-3f, -7.75f, 100.0f, 0.1f};

TEST(PythonFixtureTest, ObservationDecodes) {
  const std::string bytes = ReadFixture("observation");
  ASSERT_FALSE(bytes.empty());
  const Value doc = Unpack(bytes);
  EXPECT_THAT(Keys(doc), ElementsAre("observation/image", "observation/wrist_image",
                                     "observation/state", "prompt"));
  // numpy arrays arrive with BIN keys.
  EXPECT_EQ(doc.Find("observation/image")->as_map()[0].first, Value::Bin("__ndarray__"));

  const NdArray image = Field(doc, "observation/image");
  EXPECT_EQ(image.dtype, "|u1");
  EXPECT_THAT(image.shape, ElementsAre(4, 6, 3));
  EXPECT_EQ(image.data, ImageBytes(72, 7, 0));
  const NdArray wrist = Field(doc, "observation/wrist_image");
  EXPECT_EQ(wrist.data, ImageBytes(72, 3, 1));

  const NdArray state = Field(doc, "observation/state");
  EXPECT_EQ(state.dtype, "<f4");
  EXPECT_THAT(state.shape, ElementsAre(8));
  EXPECT_EQ(state.data, RawBytes(kState));
  std::vector<double> want(kState.begin(), kState.end());
  EXPECT_THAT(NdArrayToDoubles(state), ElementsAreArray(want));

  EXPECT_EQ(doc.Find("prompt")->as_str(), "put the red cube in the bowl");
}

TEST(PythonFixtureTest, ObservationBuiltHereHasPythonsBytes) {
  NdArray image{"|u1", {4, 6, 3}, ImageBytes(72, 7, 0)};
  NdArray wrist{"|u1", {4, 6, 3}, ImageBytes(72, 3, 1)};
  NdArray state{"<f4", {8}, RawBytes(kState)};
  Value doc = Value::Map({});
  doc.Set("observation/image", EncodeNdArray(image))
      .Set("observation/wrist_image", EncodeNdArray(wrist))
      .Set("observation/state", EncodeNdArray(state))
      .Set("prompt", Value::Str("put the red cube in the bowl"));
  EXPECT_EQ(Pack(doc), ReadFixture("observation"));
}

TEST(PythonFixtureTest, ReplyWithNestedMapsDecodes) {
  const Value doc = Unpack(ReadFixture("reply"));
  EXPECT_THAT(Keys(doc), ElementsAre("actions", "policy_timing", "server_timing", "meta"));
  const NdArray actions = Field(doc, "actions");
  EXPECT_EQ(actions.dtype, "<f8");
  EXPECT_THAT(actions.shape, ElementsAre(10, 7));
  const std::vector<double> values = NdArrayToDoubles(actions);
  ASSERT_EQ(values.size(), 70u);
  for (int i = 0; i < 70; ++i) EXPECT_EQ(values[i], i / 8.0 - 2.0) << i;

  const Value& timing = *doc.Find("policy_timing");
  EXPECT_EQ(timing.Find("infer_ms")->as_number(), 12.5);
  EXPECT_EQ(timing.Find("steps")->as_int(), 3);
  EXPECT_EQ(doc.Find("server_timing")->Find("infer_ms")->as_number(), 13.75);

  const Value& meta = *doc.Find("meta");
  EXPECT_EQ(meta.Find("name")->as_str(), "pi0");
  EXPECT_EQ(*meta.Find("version"), Value::Array({Value::Int(1), Value::Int(2), Value::Int(3)}));
  EXPECT_TRUE(meta.Find("ok")->as_bool());
  EXPECT_TRUE(meta.Find("missing")->is_nil());
  EXPECT_EQ(meta.Find("negative")->as_int(), -5);
  EXPECT_EQ(meta.Find("big")->as_int(), std::int64_t{1} << 40);
  EXPECT_EQ(*meta.Find("whole"), Value::Float(2.0));  // stays a float64
  EXPECT_TRUE(meta.Find("huge")->is_uint64());
  EXPECT_EQ(meta.Find("huge")->as_uint64(), std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(meta.Find("min")->as_int(), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(meta.Find("blob")->as_bin(), std::string("\x00\x01\xff", 3));
  EXPECT_TRUE(meta.Find("empty_map")->as_map().empty());
  EXPECT_TRUE(meta.Find("empty_list")->as_array().empty());
  EXPECT_EQ(meta.Find("unicode")->as_str(), "caf\xc3\xa9 \xe2\x9c\x93");
}

TEST(PythonFixtureTest, NumpyScalarsDecode) {
  const Value doc = Unpack(ReadFixture("scalars"));
  ASSERT_TRUE(doc.is_map());
  for (const char* key : {"count", "small", "score", "flag"}) {
    ASSERT_NE(doc.Find(key), nullptr) << key;
    EXPECT_TRUE(IsNpGeneric(*doc.Find(key))) << key;
  }
  EXPECT_EQ(DecodeNpGeneric(*doc.Find("count")), Value::Int(7));
  EXPECT_EQ(DecodeNpGeneric(*doc.Find("small")), Value::Int(200));
  EXPECT_EQ(DecodeNpGeneric(*doc.Find("score")), Value::Float(0.5));
  EXPECT_EQ(DecodeNpGeneric(*doc.Find("flag")), Value::Bool(true));
}

TEST(PythonFixtureTest, EveryDtypeDecodes) {
  const Value doc = Unpack(ReadFixture("dtypes"));
  const NdArray b1 = Field(doc, "b1");
  EXPECT_EQ(b1.dtype, "|b1");
  EXPECT_EQ(b1.data, std::string("\x01\x00\x01", 3));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "u1")), ElementsAre(0, 255));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "i1")), ElementsAre(-128, 127));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "u2")), ElementsAre(0, 65535));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "i2")), ElementsAre(-32768, 32767));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "u4")), ElementsAre(0, 4294967295.0));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "i4")), ElementsAre(-2147483648.0, 2147483647.0));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "u8")), ElementsAre(0, 9007199254740992.0));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "i8")),
              ElementsAre(-9007199254740992.0, 9007199254740992.0));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "f2")),
              ElementsAre(1.5, -2.0, 65504.0, 5.9604644775390625e-08));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "f4")), ElementsAre(0.25, -3.5));
  EXPECT_THAT(NdArrayToDoubles(Field(doc, "f8")), ElementsAre(0.1, -1e300));
  const NdArray scalar = Field(doc, "scalar0d");
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_THAT(NdArrayToDoubles(scalar), ElementsAre(4.5));
  const NdArray empty = Field(doc, "empty");
  EXPECT_THAT(empty.shape, ElementsAre(0, 3));
  EXPECT_TRUE(empty.data.empty());
}

TEST(PythonFixtureTest, DocumentedByteExample) {
  const std::string bytes = ReadFixture("doc_example");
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
  EXPECT_EQ(bytes, expected);
}

TEST(PythonFixtureTest, RepackingReproducesPythonsBytes) {
  for (const char* name : {"observation", "reply", "scalars", "dtypes", "doc_example"}) {
    const std::string bytes = ReadFixture(name);
    ASSERT_FALSE(bytes.empty()) << name;
    EXPECT_EQ(Pack(Unpack(bytes)), bytes) << name;
  }
}

// Must match check_cpp_output.py.
TEST(PythonInteropTest, WritesDocumentForPython) {
  Value nested = Value::Map({});
  nested.Set("flag", Value::Bool(false))
      .Set("none", Value::Nil())
      .Set("f64", Value::Float(0.1))
      .Set("list", Value::Array({Value::Int(1), Value::Int(-2), Value::Str("x")}))
      .Set("bytes", Value::Bin(std::string("\x00\xfe", 2)));
  Value doc = Value::Map({});
  doc.Set("observation/image", EncodeNdArray({"|u1", {2, 3, 3}, ImageBytes(18, 11, 0)}))
      .Set("observation/state", EncodeNdArray({"<f4", {3}, RawBytes<float>({0.5f, -1.25f, 3.0f})}))
      .Set("prompt", Value::Str("stack the blocks"))
      .Set("steps", Value::Int(42))
      .Set("nested", nested);
  const std::string bytes = Pack(doc);
  EXPECT_EQ(Unpack(bytes), doc);

  const std::filesystem::path dir = FixtureDir();
  std::filesystem::create_directories(dir);
  const std::filesystem::path temporary = dir / "cpp_output.msgpack.part";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    ASSERT_TRUE(out.good()) << "cannot write " << temporary;
  }
  std::filesystem::rename(temporary, dir / "cpp_output.msgpack");
}

}  // namespace
}  // namespace wiser::transport
