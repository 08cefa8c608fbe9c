# Tests of wiser_render (the OSMesa renderer): included from the tests'
# CMakeLists.txt; needs the wiser_render target and GoogleTest.
if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

add_executable(renderer_test ${CMAKE_CURRENT_LIST_DIR}/renderer_test.cc)
target_link_libraries(renderer_test PRIVATE wiser_render GTest::gtest_main GTest::gmock)
gtest_discover_tests(renderer_test)
