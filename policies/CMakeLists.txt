# wiser_policies: the policy interface, the openpi message codec, socket
# policies (over wiser_transport) and built-in policies. Depends on
# wiser_tasks; no renderer, no episode loop (that is benchmark/).
add_subdirectory(transport)
add_subdirectory(scoring)
add_library(wiser_policies policy.cc metadata_rules.cc openpi_messages.cc socket_policy.cc
  dial_in_server.cc expert_policy.cc)
target_link_libraries(wiser_policies PUBLIC wiser_tasks wiser_transport wiser_point_cloud
                      nlohmann_json::nlohmann_json)
wiser_headers(wiser_policies)
include(builtin_policies.cmake)
