# wiser_scenes: robot description, world model, contact physics, control.
# The only target that includes Simbody and urdfdom.
add_library(wiser_scenes
  image.cc
  visual.cc
  urdf_model.cc
  multibody_builder.cc
  contact_force.cc
  robot.cc
  world.cc
  test_cards.cc
  simulation.cc
  implicit_euler.cc
  inverse_kinematics.cc
)
target_link_libraries(wiser_scenes
  PUBLIC Eigen3::Eigen wiser_common
  PRIVATE SimTKsimbody SimTKmath SimTKcommon urdfdom::urdfdom_model
          opencv::core opencv::imgproc opencv::imgcodecs)
target_include_directories(wiser_scenes PRIVATE ${Simbody_INCLUDE_DIR})
# Simbody 3.7's index types are ambiguous under C++20's reversed operator==
# rules (GCC 12 rejects its headers), so this target, the only one that
# includes Simbody, is C++17; its public headers stay C++17-compatible.
set_target_properties(wiser_scenes PROPERTIES CXX_STANDARD 17)
target_compile_definitions(wiser_scenes PUBLIC
  WISER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
wiser_headers(wiser_scenes HEADERS layout.h world_impl.h)

# wiser_render: the only target that links OSMesa / GL.
add_library(wiser_render render/renderer.cc render/meshes.cc render/shaders.cc render/render_bench.cc)
target_link_libraries(wiser_render PUBLIC wiser_scenes PRIVATE PkgConfig::OSMESA)
target_compile_definitions(wiser_render PRIVATE GL_GLEXT_PROTOTYPES)
wiser_headers(wiser_render)
add_subdirectory(point_cloud)
