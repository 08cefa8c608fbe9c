// The openpi-compatible messages: observation maps out, action chunks and
// handshake metadata in. Pure codec (msgpack Values), no sockets.
//
// Keys, shapes, dtypes and units are documented for users in docs/policies.md.
#pragma once

#include <string>

#include "policies/policy.h"
#include "policies/transport/msgpack_value.h"

namespace wiser::policies {

inline constexpr const char* kOpenpiProtocol = "openpi-websocket/1";

// Reads a handshake metadata map: `replan_steps`, `needs_wrist_camera`,
// `wiser/observations`, `wiser/episode_events`, `control_mode` (its
// canonical name in PolicyInfo::control_mode), validated by the rules of
// metadata_rules.h; other keys are kept in `metadata` and otherwise ignored.
// Throws PolicyError(kHandshakeInvalid) "handshake: metadata <the rule's
// problem>" naming the key, the value and what is valid.
// `wiser/adapter`, `wiser/image_size` and `wiser/gripper` choose the adapter
// (adapters.h), field by field under `adapter_flags`.
PolicyInfo ParseMetadata(const transport::Value& metadata, const AdapterChoice& adapter_flags = {});

// The observation map for one query (see docs/policies.md), in the keys,
// image size and state layout of info.adapter.
transport::Value EncodeObservation(const Observation& observation, const PolicyInfo& info);

// The RoboArena-style episode-start message.
transport::Value EncodeResetEvent(const EpisodeContext& context);

// Validates a reply map and returns its action chunk of rows `width` wide
// (tasks::ActionSize of the policy's control mode; 8 in pd_joint_pos);
// `timing` gets the reply's `policy_timing` / `server_timing` maps. Throws
// PolicyError with kMissingActions, kBadDtype, kBadShape or kEmptyChunk
// naming what was expected and what arrived. NaN/Inf are checked by the
// runner on the rows it executes (kNonFiniteAction). `adapter`: the last
// (gripper) column is converted to wiser's sign.
ActionChunk DecodeActionReply(const transport::Value& reply, int width = scenes::kActionSize,
                              const Adapter& adapter = {});

}  // namespace wiser::policies
