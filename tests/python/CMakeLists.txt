# Python side of the policy protocol (policies/python/wiser_policy.py), run with Debian's
# /usr/bin/python3 (python3-numpy, python3-msgpack, python3-websockets). Each test gets the wiser
# binary and a work folder; codec_test and python_roundtrip_test need neither.

add_test(NAME python_codec
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/codec_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/codec_work)
set_tests_properties(python_codec PROPERTIES TIMEOUT 60)

add_test(NAME python_roundtrip
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_roundtrip_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/roundtrip_work)
set_tests_properties(python_roundtrip PROPERTIES TIMEOUT 120)

# Every wiser run inside these two has its own subprocess timeout, so a hang fails a check.
add_test(NAME python_e2e
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/e2e_work)
set_tests_properties(python_e2e PROPERTIES TIMEOUT 900)

add_test(NAME python_robustness
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/robustness_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/robustness_work)
set_tests_properties(python_robustness PROPERTIES TIMEOUT 900)

# Resume, retries, the pinned policy identity, one policy state per episode stream, counting,
# `wiser_policy.py check`, fail-fast (tests/python/run_integrity_test.py).
add_test(NAME python_run_integrity
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_integrity_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/run_integrity_work)
set_tests_properties(python_run_integrity PROPERTIES TIMEOUT 900)

# The handshake's metadata rules: one table on both sides, the same verdicts.
add_executable(metadata_rules_tool ${PROJECT_SOURCE_DIR}/tests/policies/rules/metadata_rules_tool.cc)
target_link_libraries(metadata_rules_tool PRIVATE wiser_policies)
add_test(NAME python_metadata_rules
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/metadata_rules_test.py
                 $<TARGET_FILE:metadata_rules_tool> ${CMAKE_CURRENT_BINARY_DIR}/metadata_rules_work)
set_tests_properties(python_metadata_rules PROPERTIES TIMEOUT 60)

add_test(NAME python_serve_hostile
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/serve_hostile_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/serve_hostile_work)
set_tests_properties(python_serve_hostile PROPERTIES TIMEOUT 900)

set_tests_properties(python_codec python_roundtrip python_e2e python_robustness
                     python_run_integrity python_metadata_rules python_serve_hostile PROPERTIES
                     LABELS python ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
