# wiser_policies: the policy interface, the openpi message codec and socket
# policies (over wiser_transport). Depends on wiser_tasks; no renderer, no
# episode loop (that is benchmark/). The subfolders are libraries of their
# own: transport/ (wiser_transport), scoring/ (wiser_scoring and its http/ and
# mini/ backends) and builtin/ (wiser_builtin_policies).
add_subdirectory(transport)
add_library(wiser_policies policy.cc adapters.cc metadata_rules.cc observation_fields.cc
  openpi_messages.cc socket_policy.cc
  dial_in_server.cc)
target_link_libraries(wiser_policies PUBLIC wiser_tasks wiser_transport wiser_point_cloud
                      nlohmann_json::nlohmann_json
                      PRIVATE opencv::core opencv::imgproc)
wiser_headers(wiser_policies)
add_subdirectory(scoring)
add_subdirectory(builtin)
