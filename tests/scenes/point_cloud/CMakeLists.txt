# Tests of wiser_point_cloud; they render the default world, so they link
# wiser_render (OSMesa) too. Registered like renderer_test.
if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

add_executable(point_cloud_test point_cloud_test.cc)
target_link_libraries(point_cloud_test
  PRIVATE wiser_point_cloud wiser_render GTest::gtest_main GTest::gmock)
gtest_discover_tests(point_cloud_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
