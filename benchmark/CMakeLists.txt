# wiser_benchmark: episode runner and CLI. The `wiser` binary.
add_library(wiser_benchmark cli_flags.cc sim_commands.cc task_flags.cc expert_command.cc
  demos_command.cc episode_runner.cc evaluation.cc replay.cc eval_commands.cc
  bench_socket.cc report_commands.cc builtin_policies.cc gwm_commands.cc progress.cc)
target_link_libraries(wiser_benchmark PUBLIC wiser_policies wiser_builtin_policies wiser_tasks
  wiser_render wiser_runs wiser_reports
  PRIVATE opencv::core opencv::imgproc opencv::imgcodecs opencv::videoio msgpackc-cxx Boost::boost
          Threads::Threads)
target_compile_definitions(wiser_benchmark PUBLIC
  WISER_VERSION="${PROJECT_VERSION}" WISER_GIT_REVISION="${WISER_GIT_REVISION}"
  WISER_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

add_executable(wiser main.cc)
target_link_libraries(wiser PRIVATE wiser_benchmark)
set_target_properties(wiser PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
