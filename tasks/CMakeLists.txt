# wiser_tasks: task catalog, pictures, metrics, the privileged expert,
# demonstrations, and the scripted grasp check. Depends on wiser_scenes.
add_library(wiser_tasks
  grasp_check.cc
  metrics.cc
  expert.cc
  waypoint_planner.cc
)
target_link_libraries(wiser_tasks PUBLIC wiser_scenes nlohmann_json::nlohmann_json)
