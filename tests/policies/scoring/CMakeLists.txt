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

# scoring_mini_test: the mini backend (LibTorch) on stand-in TorchScript
# modules that make_mini_stand_in.py scripts with Debian's python3-torch (the
# version libtorch-dev loads) in the CTest fixture scoring_mini_fixtures. Its
# own executable, so that only it links LibTorch; it links the built-in
# registry to check the backend's entry.
set(SCORING_MINI_FIXTURES_DIR ${CMAKE_CURRENT_BINARY_DIR}/mini_fixtures)
add_executable(scoring_mini_test mini_backend_test.cc)
target_link_libraries(scoring_mini_test PRIVATE wiser_scoring_mini wiser_builtin_policies
                      GTest::gtest_main GTest::gmock)
add_test(NAME scoring.mini_make_stand_in
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_mini_stand_in.py
                 ${SCORING_MINI_FIXTURES_DIR})
set_tests_properties(scoring.mini_make_stand_in PROPERTIES
  FIXTURES_SETUP scoring_mini_fixtures TIMEOUT 120)
gtest_discover_tests(scoring_mini_test TEST_PREFIX "scoring."
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120
    FIXTURES_REQUIRED scoring_mini_fixtures
    ENVIRONMENT "WISER_MINI_FIXTURES=${SCORING_MINI_FIXTURES_DIR}")
