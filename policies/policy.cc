#include "policies/policy.h"

#include <array>
#include <utility>

namespace wiser::policies {
namespace {

constexpr std::array<std::pair<ErrorReason, const char*>, 14> kReasonNames = {{
    {ErrorReason::kConnectFailed, "connect_failed"},
    {ErrorReason::kHandshakeInvalid, "handshake_invalid"},
    {ErrorReason::kReplyNotMsgpack, "reply_not_msgpack"},
    {ErrorReason::kMessageTooLarge, "message_too_large"},
    {ErrorReason::kMissingActions, "missing_actions"},
    {ErrorReason::kBadDtype, "bad_dtype"},
    {ErrorReason::kBadShape, "bad_shape"},
    {ErrorReason::kEmptyChunk, "empty_chunk"},
    {ErrorReason::kNonFiniteAction, "non_finite_action"},
    {ErrorReason::kServerError, "server_error"},
    {ErrorReason::kStepTimeout, "step_timeout"},
    {ErrorReason::kDisconnected, "disconnected"},
    {ErrorReason::kPolicyFailed, "policy_failed"},
    {ErrorReason::kSimulationFailed, "simulation_failed"},
}};

}  // namespace

const char* ErrorReasonName(ErrorReason reason) {
  for (const auto& [r, name] : kReasonNames) {
    if (r == reason) return name;
  }
  return "unknown";
}

ErrorReason ParseErrorReason(const std::string& name) {
  std::string valid;
  for (const auto& [r, n] : kReasonNames) {
    if (name == n) return r;
    valid += (valid.empty() ? "" : ", ") + std::string(n);
  }
  throw std::invalid_argument("unknown error reason '" + name + "'; valid: " + valid);
}

bool IsProtocolError(const std::string& reason) {
  for (const ErrorReason r :
       {ErrorReason::kHandshakeInvalid, ErrorReason::kReplyNotMsgpack,
        ErrorReason::kMessageTooLarge, ErrorReason::kMissingActions, ErrorReason::kBadDtype,
        ErrorReason::kBadShape, ErrorReason::kEmptyChunk}) {
    if (reason == ErrorReasonName(r)) return true;
  }
  return false;
}

bool FailsFast(const std::string& reason) {
  return IsProtocolError(reason) || reason == ErrorReasonName(ErrorReason::kServerError);
}

std::vector<std::string> ObservationRequest::Names() const {
  std::vector<std::string> names;
  if (wrist_image) names.push_back("wrist_image");
  if (first_image) names.push_back("first_image");
  if (depth) names.push_back("depth");
  if (segmentation) names.push_back("segmentation");
  if (point_cloud) names.push_back("point_cloud");
  if (tcp_pose) names.push_back("tcp_pose");
  return names;
}

bool ObservationRequest::Add(const std::string& name) {
  for (auto [flag_name, flag] :
       {std::pair{"wrist_image", &ObservationRequest::wrist_image},
        std::pair{"first_image", &ObservationRequest::first_image},
        std::pair{"depth", &ObservationRequest::depth},
        std::pair{"segmentation", &ObservationRequest::segmentation},
        std::pair{"point_cloud", &ObservationRequest::point_cloud},
        std::pair{"tcp_pose", &ObservationRequest::tcp_pose}}) {
    if (name == flag_name) {
      this->*flag = true;
      return true;
    }
  }
  return false;
}

nlohmann::json ObservationRequest::ToJson() const { return Names(); }

}  // namespace wiser::policies
