# wiser_benchmark: the evaluation library: the episode runner, evaluation runs
# (plan, workers, the run folder; work selection, identity guard and stop rule
# each on their own), replay verification, the demonstration recorder, the
# wiser-mini pretraining corpus and the progress line. It returns results;
# the command line prints them.
add_library(wiser_benchmark episode_runner.cc observation_renderer.cc evaluation.cc
  work_selection.cc identity_guard.cc stop_rule.cc replay.cc demo_recorder.cc progress.cc corpus.cc
  scene_facts.cc)
target_link_libraries(wiser_benchmark PUBLIC wiser_policies wiser_tasks wiser_render wiser_runs
  PRIVATE opencv::core opencv::imgproc opencv::imgcodecs opencv::videoio msgpackc-cxx Boost::boost
          Threads::Threads)
target_compile_definitions(wiser_benchmark PUBLIC
  WISER_VERSION="${PROJECT_VERSION}" WISER_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
wiser_headers(wiser_benchmark)

# wiser_cli: the `wiser` command line, one file per command, and the flags the
# commands share. The `wiser` binary.
add_library(wiser_cli
  cli/cli_flags.cc cli/task_flags.cc cli/eval_flags.cc cli/scene_flags.cc cli/report_flags.cc
  cli/builtin_policy_flags.cc cli/run_tables.cc
  cli/render_command.cc cli/grasp_check_command.cc cli/expert_command.cc cli/demos_command.cc
  cli/eval_command.cc cli/serve_command.cc cli/replay_command.cc cli/merge_command.cc
  cli/sweep_command.cc cli/report_command.cc cli/leaderboard_command.cc cli/web_command.cc
  cli/bench_command.cc cli/bench_sim_command.cc cli/mujoco_peer.cc cli/bench_demos_command.cc
  cli/bench_socket_command.cc cli/bench_env_command.cc cli/bench_gwm_command.cc
  cli/corpus_command.cc cli/facts_command.cc cli/export_command.cc)
target_link_libraries(wiser_cli PUBLIC wiser_benchmark wiser_builtin_policies wiser_reports
  wiser_datasets
  PRIVATE Threads::Threads)
wiser_headers(wiser_cli HEADERS cli/commands.h)

# The MuJoCo yardstick of `wiser bench sim --peer mujoco` is compiled when
# MuJoCo's headers are found and loads libmujoco.so at run time: wiser itself
# never links or needs MuJoCo.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
if(MUJOCO_INCLUDE_DIR)
  set_source_files_properties(cli/mujoco_peer.cc PROPERTIES
    COMPILE_DEFINITIONS WISER_HAVE_MUJOCO_HEADERS)
  if(NOT MUJOCO_INCLUDE_DIR IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
    set_property(SOURCE cli/mujoco_peer.cc APPEND PROPERTY INCLUDE_DIRECTORIES
                 ${MUJOCO_INCLUDE_DIR})
  endif()
  target_link_libraries(wiser_cli PRIVATE ${CMAKE_DL_LIBS})
  message(STATUS "MuJoCo headers in ${MUJOCO_INCLUDE_DIR}: wiser bench sim --peer mujoco is built")
else()
  message(STATUS "MuJoCo headers not found: wiser bench sim --peer mujoco is not built")
endif()

add_executable(wiser cli/main.cc)
target_link_libraries(wiser PRIVATE wiser_cli)
set_target_properties(wiser PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
