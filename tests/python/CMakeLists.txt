# Python side of the policy protocol (policies/python/wiser_policy.py), run with Debian's
# /usr/bin/python3 (python3-numpy, python3-msgpack, python3-websockets). Each test gets the wiser
# binary and a work folder; codec_test and python_roundtrip_test need neither.

# wiser_python_test(NAME SCRIPT WORK_DIR TIMEOUT_S): /usr/bin/python3 SCRIPT <wiser> <build>/WORK_DIR.
function(wiser_python_test name script work timeout)
  add_test(NAME ${name}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/${script}
                   $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/${work})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout})
endfunction()

wiser_python_test(python_codec codec_test.py codec_work 60)

wiser_python_test(python_roundtrip python_roundtrip_test.py roundtrip_work 120)

# Every wiser run inside these two has its own subprocess timeout, so a hang fails a check.
wiser_python_test(python_e2e e2e_test.py e2e_work 900)

wiser_python_test(python_robustness robustness_test.py robustness_work 900)

# Resume, retries, the pinned policy identity, one policy state per episode stream, counting,
# `wiser_policy.py check`, fail-fast (tests/python/run_integrity_test.py).
wiser_python_test(python_run_integrity run_integrity_test.py run_integrity_work 900)

# The handshake's metadata rules: one table on both sides, the same verdicts.
add_executable(metadata_rules_tool ${PROJECT_SOURCE_DIR}/tests/policies/rules/metadata_rules_tool.cc)
target_link_libraries(metadata_rules_tool PRIVATE wiser_policies)
add_test(NAME python_metadata_rules
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/metadata_rules_test.py
                 $<TARGET_FILE:metadata_rules_tool> ${CMAKE_CURRENT_BINARY_DIR}/metadata_rules_work)
set_tests_properties(python_metadata_rules PROPERTIES TIMEOUT 60)

wiser_python_test(python_serve_hostile serve_hostile_test.py serve_hostile_work 900)

# The learned-policy path in miniature (policies/python/examples/chunk_policy, python3-torch):
# demonstrations, one training step on two of them, the server, one episode over the socket.
wiser_python_test(python_chunk_policy chunk_policy_test.py chunk_policy_work 600)

set_tests_properties(python_codec python_roundtrip python_e2e python_robustness
                     python_run_integrity python_metadata_rules python_serve_hostile
                     python_chunk_policy PROPERTIES
                     LABELS python ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# wiser-mini in miniature (mini/): the corpus does not depend on the catalog, resumes
# byte-identically, and a tiny configuration trains and exports (tests/mini/mini_test.py).
add_test(NAME mini_pretraining
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/mini/mini_test.py
                 $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/mini_work)
set_tests_properties(mini_pretraining PROPERTIES TIMEOUT 600 LABELS python
                     ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# The corpus language's logical forms, arithmetic and counting facts (mini/language.py).
add_test(NAME mini_language
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/mini/language_test.py)
set_tests_properties(mini_language PROPERTIES LABELS python ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
