add_executable(datasets_test parquet_writer_test.cc tfrecord_writer_test.cc)
target_link_libraries(datasets_test PRIVATE wiser_datasets GTest::gtest_main GTest::gmock)
gtest_discover_tests(datasets_test TEST_PREFIX "datasets." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# `wiser export` read back by independent readers (export_test.py); the npm
# Parquet readers are installed once under the build folder, never skipped.
foreach(format lerobot-v2.1 lerobot-v3 rlds)
  add_test(NAME export_${format}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/export_test.py $<TARGET_FILE:wiser>
                   ${CMAKE_CURRENT_BINARY_DIR}/export_${format}_work ${PROJECT_BINARY_DIR}/npm ${format})
  set_tests_properties(export_${format} PROPERTIES TIMEOUT 600 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1
                       RESOURCE_LOCK export_npm)
endforeach()
