# wiser_tasks: task catalog, pictures, metrics, the privileged expert, the
# demonstration file format, and the scripted grasp check. Depends on
# wiser_scenes; links no GL (demonstration recording, which renders, is in
# benchmark/).

# HarfBuzz shapes emoji sequences (flags, keycaps, ZWJ) into the font's one
# glyph (pictures); GLOBAL, since the static library's users link it too.
pkg_check_modules(HARFBUZZ REQUIRED IMPORTED_TARGET GLOBAL harfbuzz)
add_library(wiser_tasks
  asset_pack.cc
  catalog.cc
  control_modes.cc
  demo_file.cc
  expert.cc
  grasp_check.cc
  metrics.cc
  picture_shapes.cc
  pictures.cc
  rollout.cc
  scene_setup.cc
  task_selection.cc
  waypoint_planner.cc
)
target_link_libraries(wiser_tasks
  PUBLIC wiser_scenes nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::HDF5 PkgConfig::DEFLATE yaml-cpp Freetype::Freetype PkgConfig::HARFBUZZ
          opencv::core opencv::imgproc opencv::imgcodecs)
wiser_headers(wiser_tasks)
