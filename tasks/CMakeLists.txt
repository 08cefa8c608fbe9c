# wiser_tasks: task catalog, metrics, expert, demonstrations; for now the
# scripted grasp check. Depends on wiser_scenes.
add_library(wiser_tasks grasp_check.cc)
target_link_libraries(wiser_tasks PUBLIC wiser_scenes)
