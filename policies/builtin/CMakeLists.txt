# wiser_builtin_policies: the planners and baselines that run inside the
# harness (GWM-MPC and its variants, random-skill, instruction-recall, the
# privileged expert), their proposal library and the registry of built-in
# policies and backends (builtin_registry.h). Links the renderer because
# GWM-MPC renders its candidates' clips.
add_library(wiser_builtin_policies
  demo_library.cc
  gwm_mpc_policy.cc
  baselines.cc
  expert_policy.cc
  builtin_registry.cc
)
# The scorer interface and the offline backends come from wiser_scoring, the
# HTTP backends (embeddings, gwm-server) from wiser_scoring_http, the mini
# backend (LibTorch) from wiser_scoring_mini (policies/scoring/); only the
# registry includes the mini backend's header, and torch stays inside that
# library.
target_link_libraries(wiser_builtin_policies
  PUBLIC wiser_policies wiser_tasks wiser_render wiser_scoring wiser_scoring_http
  PRIVATE wiser_scoring_mini)
wiser_headers(wiser_builtin_policies)
