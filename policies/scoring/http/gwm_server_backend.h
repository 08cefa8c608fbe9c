// The `gwm-server` scoring backend: the HTTP scoring service that accompanies
// the paper's code (the learned Grounded World Model behind an HTTP API; see
// docs/scoring.md for how to start it).
//
// API contract:
//   GET /health  -> 200 when ready (a JSON body, e.g. {"model": ...}, is kept
//                   for provenance).
//   POST /score  <- {"rgb_png_b64": base64 PNG of the current main-camera RGB,
//                    "intrinsics": 3 x 3 nested list (pixels),
//                    "world_from_cam": 4 x 4 nested list, X_WC of the main
//                      camera in the OpenCV convention (+x right, +y down,
//                      +z forward along the optical axis), metres,
//                    "instruction": the full task instruction,
//                    "candidates": [{"positions": T x 7 (arm joints, rad, at
//                                      the keyframes),
//                                    "t": T keyframe offsets (control steps),
//                                    "gripper": T gripper commands (-1 closed
//                                      .. +1 open)}, ...]}
//                -> {"scores": [N], "softmax": [N], "argmax": int}
// Score() returns "scores" (higher is better); "softmax" and "argmax" go to
// the diagnostics after they were checked.
//
// Errors: the constructor checks GET /health and throws PolicyError
// (kPolicyFailed, "gwm-server backend at URL: ...") when nothing answers after
// the retries or /health answers a status other than 200. Score() throws the
// same way for a transport failure, a status other than 200 (with the first
// 500 bytes of the body), an answer that is not JSON, lacks a field, has a
// length other than the number of candidates, holds a non-finite number, a
// softmax outside [0, 1] or not summing to 1 (within 1e-3), or an argmax out
// of range or not at a highest score; and for unusable requests (empty image
// or instruction, keyframe lists of different lengths, non-finite values).
//
// Threading: one caller at a time; one kept-alive connection.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "policies/scoring/scoring_backend.h"

namespace wiser::policies {

class HttpClient;

struct GwmServerOptions {
  // Server base URL; requests go to ENDPOINT/health and ENDPOINT/score.
  std::string endpoint = "http://127.0.0.1:8000";
  // Per attempt of one request.
  std::chrono::milliseconds timeout{120000};
  // Retries per request on connect errors, timeouts and 5xx answers.
  int retries = 3;
  std::chrono::milliseconds initial_backoff{500};
};

class GwmServerBackend final : public ScoringBackend {
 public:
  // Checks GET /health (see above). Throws std::invalid_argument for an empty
  // or invalid endpoint or bad timeout/retries, PolicyError if the server is
  // absent or not ready.
  explicit GwmServerBackend(GwmServerOptions options);
  ~GwmServerBackend() override;

  // Scores of request.candidates in order (no request when there are none).
  // diagnostics: {"softmax", "argmax", "http_ms", "attempts"}.
  ScoringResult Score(const ScoringRequest& request) override;

  // {"backend": "gwm-server", "endpoint", "privileged": false, "timeout_ms",
  //  "retries", "health": the /health body if it was JSON (else null),
  //  "model": health["model"] when present}.
  nlohmann::json Describe() const override;

  // The POST /score body for `request` (exposed for inspection and tests).
  // Throws PolicyError for an unusable request (see above).
  nlohmann::json ScoreRequestJson(const ScoringRequest& request) const;

 private:
  std::string Fail(const std::string& detail) const;

  GwmServerOptions options_;
  std::unique_ptr<HttpClient> client_;
  std::string endpoint_;   // normalised base URL
  nlohmann::json health_;  // the /health body if JSON, else null
};

}  // namespace wiser::policies
