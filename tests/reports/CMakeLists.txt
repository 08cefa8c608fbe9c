add_executable(reports_test
  failure_modes_test.cc
  run_data_test.cc
  leaderboard_test.cc
  report_formats_test.cc
  site_writer_test.cc
)
target_link_libraries(reports_test PRIVATE wiser_reports GTest::gtest_main)
gtest_discover_tests(reports_test TEST_PREFIX "reports." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The commands end to end and the site in headless Chromium (needs the wiser
# binary; Chromium comes from scripts/install-deps.sh).
if(TARGET wiser)
  add_test(NAME reports_site_chromium
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/site_test.py
                   $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/site_work)
  set_tests_properties(reports_site_chromium PROPERTIES TIMEOUT 600)
endif()
