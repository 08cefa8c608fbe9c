# wiser_scoring_http: the HTTP scoring backends of the GWM-MPC planner
# (`embeddings`: an OpenAI-compatible /v1/embeddings server such as vLLM with
# Qwen3-VL-Embedding; `gwm-server`: the paper's scoring service), their
# Boost.Beast HTTP/1.1 client and PNG/base64 encoding. The scorer interface
# (scoring_backend.h) uses the policy interface, so it links wiser_policies;
# Boost and OpenCV stay private.
add_library(wiser_scoring_http
  http_client.cc
  png_base64.cc
  embeddings_backend.cc
  gwm_server_backend.cc
)
target_link_libraries(wiser_scoring_http
  PUBLIC wiser_policies wiser_scenes nlohmann_json::nlohmann_json
  PRIVATE Boost::boost Threads::Threads opencv::core opencv::imgcodecs opencv::imgproc)
wiser_headers(wiser_scoring_http HEADERS scoring_backend.h http_answer_reader.h)

# wiser_scoring_mini: the `mini` backend (wiser-mini, a small embedding model
# trained here, exported from Python as TorchScript and run in-process with
# LibTorch; mini_backend.h). Debian's libtorch-dev 1.13.1 (the version of
# python3-torch, which exports the weights) ships TorchConfig.cmake in
# /usr/lib/x86_64-linux-gnu/cmake/Torch. This is the only target that includes
# torch headers (slow to compile); torch stays private, so its headers and
# compile flags reach no other target. It shares the header-only scorer
# interface (scoring_backend.h) with wiser_scoring_http rather than linking
# the HTTP client it does not use.
find_package(Torch 1.13 REQUIRED CONFIG)
add_library(wiser_scoring_mini mini_backend.cc)
target_link_libraries(wiser_scoring_mini
  PUBLIC wiser_policies wiser_scenes nlohmann_json::nlohmann_json
  PRIVATE wiser_common torch)
wiser_headers(wiser_scoring_mini HEADERS scoring_backend.h)
