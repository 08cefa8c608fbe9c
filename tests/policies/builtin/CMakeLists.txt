# The built-in policies (proposal library, GWM-MPC planner, offline scoring
# backends, baselines) and a few end-to-end episodes through the runner.
# One CTest test for the whole binary, not one per case: the cases share the
# demonstration libraries the binary records (about 5 s each), which
# per-case processes would record again and again.
add_executable(builtin_policies_test builtin_policies_test.cc)
target_link_libraries(builtin_policies_test PRIVATE wiser_builtin_policies wiser_cli
                      GTest::gtest_main)
add_test(NAME builtin_policies_test COMMAND builtin_policies_test)
set_tests_properties(builtin_policies_test PROPERTIES TIMEOUT 900)

# `wiser eval --policy gwm-mpc|gt-mpc ...` through the binary.
add_test(NAME builtin_policies_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:wiser>
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
set_tests_properties(builtin_policies_cli PROPERTIES TIMEOUT 300)
