# Tests of wiser_render (the OSMesa renderer and its meshes), included from
# tests/CMakeLists.txt. Needs the wiser_render target and GoogleTest.
if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

add_executable(renderer_test ${CMAKE_CURRENT_LIST_DIR}/renderer_test.cc)
target_link_libraries(renderer_test PRIVATE wiser_render GTest::gtest_main GTest::gmock)
gtest_discover_tests(renderer_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
