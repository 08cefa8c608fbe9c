# wiser_tasks: task catalog, pictures, metrics, the privileged expert,
# demonstrations, and the scripted grasp check. Depends on wiser_scenes.
add_library(wiser_tasks
  asset_pack.cc
  catalog.cc
  demo_file.cc
  demo_recorder.cc
  expert.cc
  grasp_check.cc
  metrics.cc
  picture_shapes.cc
  pictures.cc
  scene_setup.cc
  task_selection.cc
  waypoint_planner.cc
)
target_link_libraries(wiser_tasks
  PUBLIC wiser_scenes wiser_render nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::HDF5 PkgConfig::DEFLATE yaml-cpp Freetype::Freetype opencv::core opencv::imgproc opencv::imgcodecs)
