find_package(GTest REQUIRED)
include(GoogleTest)

# Tests include their own helpers from the source root ("tests/support/...");
# the libraries' headers come with the libraries they link.
set(WISER_TEST_INCLUDE ${PROJECT_BINARY_DIR}/include/wiser_tests)
file(REMOVE_RECURSE ${WISER_TEST_INCLUDE})
file(MAKE_DIRECTORY ${WISER_TEST_INCLUDE})
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${WISER_TEST_INCLUDE}/tests SYMBOLIC)
include_directories(${WISER_TEST_INCLUDE})

add_executable(runs_test
  common/numeric_test.cc
  runs/rates_test.cc
  runs/run_folder_test.cc
)
target_link_libraries(runs_test PRIVATE wiser_runs GTest::gtest_main GTest::gmock)
target_compile_definitions(runs_test PRIVATE WISER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(runs_test TEST_PREFIX "runs." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_executable(common_test common/process_pool_test.cc common/text_test.cc
  common/worker_threads_test.cc)
target_link_libraries(common_test PRIVATE wiser_common GTest::gtest_main GTest::gmock)
gtest_discover_tests(common_test TEST_PREFIX "common." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_executable(scenes_test
  scenes/urdf_model_test.cc
  scenes/world_test.cc
  scenes/xarm6_test.cc
)
target_link_libraries(scenes_test PRIVATE wiser_tasks wiser_render GTest::gtest_main GTest::gmock)
gtest_discover_tests(scenes_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Tests of the simulator's Simbody internals (scenes/world_impl.h): C++17
# like wiser_scenes, since Simbody 3.7's headers do not compile as C++20.
add_executable(scenes_internal_test scenes/contact_jacobian_test.cc)
target_link_libraries(scenes_internal_test PRIVATE wiser_tasks SimTKsimbody SimTKmath SimTKcommon
                      GTest::gtest_main)
target_include_directories(scenes_internal_test PRIVATE ${Simbody_INCLUDE_DIR})
set_target_properties(scenes_internal_test PROPERTIES CXX_STANDARD 17)
gtest_discover_tests(scenes_internal_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(tasks_test
  tasks/asset_pack_test.cc
  tasks/catalog_test.cc
  tasks/control_modes_test.cc
  tasks/demo_file_test.cc
  tasks/pictures_test.cc
  tasks/grasp_check_test.cc
  tasks/metrics_test.cc
  tasks/expert_test.cc
  tasks/rollout_test.cc
)
target_link_libraries(tasks_test PRIVATE wiser_tasks GTest::gtest_main GTest::gmock)
gtest_discover_tests(tasks_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

include(scenes/renderer_tests.cmake)

add_test(NAME demos_h5py COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tasks/demos_test.py
         $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/demos_work)
set_tests_properties(demos_h5py PROPERTIES TIMEOUT 300)

add_executable(benchmark_test benchmark/progress_test.cc benchmark/demo_recorder_test.cc
  benchmark/work_selection_test.cc benchmark/identity_guard_test.cc benchmark/stop_rule_test.cc)
target_link_libraries(benchmark_test PRIVATE wiser_benchmark GTest::gtest_main GTest::gmock)
gtest_discover_tests(benchmark_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

if(MUJOCO_INCLUDE_DIR)
  set(WISER_CLI_TEST_PEER mujoco)
endif()
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/cli_test.sh
         $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/cli_work ${WISER_CLI_TEST_PEER})

add_executable(policies_test policies/adapters_test.cc)
target_link_libraries(policies_test PRIVATE wiser_policies GTest::gtest_main GTest::gmock)
gtest_discover_tests(policies_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_subdirectory(policies/transport)
add_subdirectory(policies/scoring)
add_subdirectory(scenes/point_cloud)
add_subdirectory(python)
add_subdirectory(fuzz)

add_test(NAME run_folders COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/run_folder_test.py
         $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/run_folder_work)
set_tests_properties(run_folders PROPERTIES TIMEOUT 600)
# A real one-node Slurm cluster: sbatch --array shards, wiser merge, compared
# with an unsharded run (needs root, slurm-wlm and munge).
add_test(NAME slurm_check COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_check.sh
         $<TARGET_FILE:wiser>)
set_tests_properties(slurm_check PROPERTIES TIMEOUT 600)
add_test(NAME kill_resume
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/kill_resume_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/kill_resume_work)
set_tests_properties(kill_resume PROPERTIES TIMEOUT 900 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
add_subdirectory(reports)
add_subdirectory(policies/builtin)
add_subdirectory(datasets)
