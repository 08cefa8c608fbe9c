# wiser_builtin_policies: the planners and baselines that run inside the
# harness (GWM-MPC and its variants, random-skill, instruction-recall), their
# proposal library, the offline scoring backends (oracle, uniform) and the
# registry of built-in policies and backends (builtin_registry.h).
# Included from policies/CMakeLists.txt; links the renderer because GWM-MPC
# renders its candidates' clips.
add_library(wiser_builtin_policies
  demo_library.cc
  gwm_mpc_policy.cc
  baselines.cc
  builtin_registry.cc
  scoring/offline_backends.cc
)
# The HTTP backends (embeddings, gwm-server) come from wiser_scoring_http, the
# mini backend (LibTorch) from wiser_scoring_mini (policies/scoring/
# CMakeLists.txt, added before this file is included); only the registry
# includes the mini backend's header, and torch stays inside that library.
target_link_libraries(wiser_builtin_policies
  PUBLIC wiser_policies wiser_tasks wiser_render wiser_scoring_http
  PRIVATE wiser_scoring_mini)
wiser_headers(wiser_builtin_policies)
