// Interop with a real Python peer: python_peer.py speaks openpi's convention with
// Python's websockets and msgpack packages (Debian's python3-websockets), as
// the server our client dials and as a client of our server.
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "policies/transport/msgpack_value.h"
#include "policies/transport/ndarray.h"
#include "policies/transport/websocket.h"

namespace wiser::transport {
namespace {

using std::chrono::milliseconds;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr milliseconds kLong{20000};

// python_peer.py in a child process, its stdout readable line by line.
class PythonPeer {
 public:
  explicit PythonPeer(const std::string& arguments) {
    const std::string command = std::string("/usr/bin/python3 ") + WISER_TRANSPORT_TEST_SOURCE_DIR +
                                "/python_peer.py " + arguments;
    pipe_ = ::popen(command.c_str(), "r");
  }
  ~PythonPeer() { Wait(); }
  bool started() const { return pipe_ != nullptr; }
  // The next line without its newline; "" at the end of the output.
  std::string ReadLine() {
    char line[1024];
    if (pipe_ == nullptr || std::fgets(line, sizeof(line), pipe_) == nullptr) return "";
    std::string s(line);
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  // Waits for the process; its exit status (-1 if it did not exit normally).
  int Wait() {
    if (pipe_ == nullptr) return status_;
    const int status = ::pclose(pipe_);
    pipe_ = nullptr;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return status_;
  }

 private:
  FILE* pipe_ = nullptr;
  int status_ = -1;
};

template <typename T>
std::string RawBytes(const std::vector<T>& values) {
  std::string out(values.size() * sizeof(T), '\0');
  std::memcpy(out.data(), values.data(), out.size());
  return out;
}

TEST(PythonPeerTest, LockStepWithAPythonPolicyServer) {
  PythonPeer peer("server");
  ASSERT_TRUE(peer.started());
  const std::string port = peer.ReadLine();
  ASSERT_FALSE(port.empty()) << "python_peer.py server printed no port";

  std::unique_ptr<WebSocket> ws = WebSocket::Dial("ws://127.0.0.1:" + port, kLong);
  const Message metadata = ws->Receive(kLong);
  ASSERT_FALSE(metadata.text);
  const Value meta = Unpack(metadata.payload);
  EXPECT_EQ(meta.Find("server")->as_str(), "python_peer");
  EXPECT_EQ(meta.Find("action_horizon")->as_int(), 4);

  for (int step = 0; step < 3; ++step) {
    const std::vector<float> state = {0.25f, -1.0f, 2.0f + static_cast<float>(step)};
    Value obs = Value::Map({});
    obs.Set("observation/image",
            EncodeNdArray({"|u1", {4, 4, 3}, std::string(48, static_cast<char>(step))}))
        .Set("observation/state", EncodeNdArray({"<f4", {3}, RawBytes(state)}))
        .Set("prompt", Value::Str("pick up the cube"));
    ws->Send(Pack(obs), /*text=*/false, kLong);
    const Message reply = ws->Receive(kLong);
    ASSERT_FALSE(reply.text) << reply.payload;
    const Value doc = Unpack(reply.payload);
    const NdArray actions = DecodeNdArray(*doc.Find("actions"));
    EXPECT_EQ(actions.dtype, "<f4");
    EXPECT_THAT(actions.shape, ElementsAre(4, 3));
    const std::vector<double> values = NdArrayToDoubles(actions);
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(values[i * 3 + j], static_cast<double>(state[j] + static_cast<float>(i)));
      }
    }
    EXPECT_EQ(doc.Find("server_timing")->Find("infer_ms")->as_number(), 1.5);
  }

  // openpi's error path: a text frame with the traceback, then close 1011.
  Value raise = Value::Map({});
  raise.Set("prompt", Value::Str("raise"));
  ws->Send(Pack(raise), false, kLong);
  const Message traceback = ws->Receive(kLong);
  EXPECT_TRUE(traceback.text);
  EXPECT_THAT(traceback.payload, HasSubstr("ValueError: raise requested"));
  try {
    ws->Receive(kLong);
    FAIL() << "no close after the traceback";
  } catch (const TransportError& e) {
    EXPECT_EQ(e.kind(), TransportError::Kind::kClosed);
    EXPECT_THAT(e.what(), HasSubstr("code 1011 (internal error), reason 'Internal server error'"));
  }
  EXPECT_EQ(peer.Wait(), 0);
}

TEST(PythonPeerTest, PythonClientAgainstOurServer) {
  WebSocketServer server("127.0.0.1", 0);
  PythonPeer peer("client " + std::to_string(server.port()));
  ASSERT_TRUE(peer.started());
  std::unique_ptr<WebSocket> ws = server.Accept(kLong);
  ASSERT_NE(ws, nullptr) << "the Python client did not connect";
  Value metadata = Value::Map({});
  metadata.Set("policy", Value::Str("wiser-test"));
  ws->Send(Pack(metadata), false, kLong);
  for (int step = 0; step < 2; ++step) {
    const Value obs = Unpack(ws->Receive(kLong).payload);
    EXPECT_EQ(obs.Find("prompt")->as_str(), "pick");
    EXPECT_EQ(DecodeNpGeneric(*obs.Find("step")), Value::Int(step));
    const NdArray image = DecodeNdArray(*obs.Find("observation/image"));
    EXPECT_THAT(image.shape, ElementsAre(2, 2, 3));
    EXPECT_EQ(image.data, std::string(12, static_cast<char>(step)));
    const NdArray state = DecodeNdArray(*obs.Find("observation/state"));
    ASSERT_EQ(state.dtype, "<f4");
    std::vector<float> doubled;
    for (const double x : NdArrayToDoubles(state)) doubled.push_back(static_cast<float>(x * 2));
    Value reply = Value::Map({});
    reply.Set("actions", EncodeNdArray({"<f4", {1, 3}, RawBytes(doubled)}));
    ws->Send(Pack(reply), false, kLong);
  }
  try {
    ws->Receive(kLong);
    FAIL() << "the Python client did not close";
  } catch (const TransportError& e) {
    EXPECT_EQ(e.kind(), TransportError::Kind::kClosed);
    EXPECT_THAT(e.what(), HasSubstr("code 1000 (normal)"));
  }
  EXPECT_EQ(peer.ReadLine(), "python_peer client: ok");
  EXPECT_EQ(peer.Wait(), 0);
}

}  // namespace
}  // namespace wiser::transport
