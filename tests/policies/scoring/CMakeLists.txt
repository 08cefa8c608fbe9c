# scoring_test: the HTTP scoring backends against fake_scoring_server.py, a
# stdlib-only Python server (Debian's /usr/bin/python3) that speaks the same
# APIs and records what it receives. Every CTest name starts with "scoring."
# (ctest -R scoring).
add_executable(scoring_test
  png_base64_test.cc
  http_client_test.cc
  embeddings_backend_test.cc
  gwm_server_backend_test.cc
)
target_link_libraries(scoring_test PRIVATE wiser_scoring_http GTest::gtest_main GTest::gmock
                      Boost::boost Threads::Threads opencv::core opencv::imgcodecs)
target_compile_definitions(scoring_test PRIVATE
  WISER_SCORING_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
gtest_discover_tests(scoring_test TEST_PREFIX "scoring."
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
