# transport_test: codec, numpy convention, Python msgpack interop and WebSockets.
# Every CTest name starts with "transport" (ctest -R transport).
set(TRANSPORT_FIXTURES_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixtures)

add_executable(transport_test
  msgpack_value_test.cc
  ndarray_test.cc
  python_fixtures_test.cc
  python_peer_test.cc
  value_json_test.cc
  websocket_test.cc
)
target_link_libraries(transport_test PRIVATE wiser_transport GTest::gtest_main GTest::gmock
                      Threads::Threads)
# The fixture folder's default for running the binary by hand (CTest passes the
# same folder), and where python_peer.py lives.
target_compile_definitions(transport_test PRIVATE
  WISER_TRANSPORT_FIXTURES_DIR="${TRANSPORT_FIXTURES_DIR}"
  WISER_TRANSPORT_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Fixtures packed by the real Python msgpack (Debian's /usr/bin/python3 has
# python3-msgpack and python3-numpy).
add_test(NAME transport_make_fixtures
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_fixtures.py
                 ${TRANSPORT_FIXTURES_DIR})
set_tests_properties(transport_make_fixtures PROPERTIES FIXTURES_SETUP transport_fixtures)

gtest_discover_tests(transport_test TEST_PREFIX "transport."
  TEST_FILTER "-PythonFixtureTest.*:PythonInteropTest.*"
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
gtest_discover_tests(transport_test TEST_PREFIX "transport."
  TEST_FILTER "PythonFixtureTest.*"
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600
    FIXTURES_REQUIRED transport_fixtures
    ENVIRONMENT "WISER_TRANSPORT_FIXTURES=${TRANSPORT_FIXTURES_DIR}")
# PythonInteropTest writes cpp_output.msgpack, which Python then decodes.
gtest_discover_tests(transport_test TEST_PREFIX "transport."
  TEST_FILTER "PythonInteropTest.*"
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600
    FIXTURES_REQUIRED transport_fixtures FIXTURES_SETUP transport_cpp_output
    ENVIRONMENT "WISER_TRANSPORT_FIXTURES=${TRANSPORT_FIXTURES_DIR}")
add_test(NAME transport_python_reads_cpp_output
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_cpp_output.py
                 ${TRANSPORT_FIXTURES_DIR})
set_tests_properties(transport_python_reads_cpp_output PROPERTIES
  FIXTURES_REQUIRED "transport_fixtures;transport_cpp_output")
