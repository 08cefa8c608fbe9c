# wiser_scoring_mini: the `mini` backend (wiser-mini, a small embedding model
# trained here, exported from Python as TorchScript and run in-process with
# LibTorch; mini_backend.h). Debian's libtorch-dev 1.13.1 (the version of
# python3-torch, which exports the weights) ships TorchConfig.cmake in
# /usr/lib/x86_64-linux-gnu/cmake/Torch. This is the only target that includes
# torch headers (slow to compile); torch stays private, so its headers and
# compile flags reach no other target. It takes the scorer interface from
# wiser_scoring rather than linking the HTTP client it does not use.
find_package(Torch 1.13 REQUIRED CONFIG)
add_library(wiser_scoring_mini mini_backend.cc)
target_link_libraries(wiser_scoring_mini
  PUBLIC wiser_scoring wiser_policies wiser_scenes nlohmann_json::nlohmann_json
  PRIVATE wiser_common torch)
wiser_headers(wiser_scoring_mini)
