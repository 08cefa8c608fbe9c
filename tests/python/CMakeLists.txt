# The Python tests: the policy protocol's Python side (policies/python/wiser_policy.py) and the
# mini package (mini/), run with Debian's /usr/bin/python3 (python3-numpy, python3-msgpack,
# python3-websockets, python3-torch). One idiom: each test is a script that reports every check
# with test_support.Checks (`ok`/`FAIL` per line, all checks run, exit 1 if any failed).

# The repository root (the mini package) and tests/python (test_support) on PYTHONPATH, as a user
# runs the scripts from the root.
set(wiser_python_environment PYTHONDONTWRITEBYTECODE=1
    "PYTHONPATH=${PROJECT_SOURCE_DIR}:${CMAKE_CURRENT_SOURCE_DIR}")

# wiser_python_test(NAME SCRIPT WORK_DIR TIMEOUT_S): /usr/bin/python3 tests/SCRIPT <wiser>
# <build>/WORK_DIR. Scripts that need neither argument ignore them.
function(wiser_python_test name script work timeout)
  add_test(NAME ${name}
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/${script}
                   $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/${work})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS python
                       ENVIRONMENT "${wiser_python_environment}")
endfunction()

wiser_python_test(python_codec python/codec_test.py codec_work 60)

wiser_python_test(python_roundtrip python/python_roundtrip_test.py roundtrip_work 120)

# Every wiser run inside these two has its own subprocess timeout, so a hang fails a check.
wiser_python_test(python_e2e python/e2e_test.py e2e_work 900)

wiser_python_test(python_robustness python/robustness_test.py robustness_work 900)

# Resume, retries, the pinned policy identity, one policy state per episode stream, counting,
# `wiser_policy.py check`, fail-fast (tests/python/run_integrity_test.py).
wiser_python_test(python_run_integrity python/run_integrity_test.py run_integrity_work 900)

# The handshake's metadata rules: one table on both sides, the same verdicts. The script gets the
# rules tool instead of wiser.
add_executable(metadata_rules_tool ${PROJECT_SOURCE_DIR}/tests/policies/rules/metadata_rules_tool.cc)
target_link_libraries(metadata_rules_tool PRIVATE wiser_policies)
add_test(NAME python_metadata_rules
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/metadata_rules_test.py
                 $<TARGET_FILE:metadata_rules_tool> ${CMAKE_CURRENT_BINARY_DIR}/metadata_rules_work)
set_tests_properties(python_metadata_rules PROPERTIES TIMEOUT 60 LABELS python
                     ENVIRONMENT "${wiser_python_environment}")

# Control modes over the socket: the mode recorded, mode_actions beside the joint actions, replay,
# the resume guard, the flag, `wiser_policy.py check`, the expert in pd_ee_delta_pose.
wiser_python_test(python_control_modes python/control_mode_test.py control_mode_work 900)

wiser_python_test(python_serve_hostile python/serve_hostile_test.py serve_hostile_work 900)

# SIGTERM / SIGINT during eval and serve (exit 143 / 130, what was recorded, the command that
# resumes, which then finishes the run), and serve ending once its dial-in client gave up.
wiser_python_test(python_interrupts python/interrupt_test.py interrupt_work 900)

# The learned-policy path in miniature (policies/python/examples/chunk_policy, python3-torch):
# demonstrations, one training step on two of them, the server, one episode over the socket.
wiser_python_test(python_chunk_policy python/chunk_policy_test.py chunk_policy_work 600)

# wiser-mini in miniature (mini/): the corpus does not depend on the catalog, resumes
# byte-identically, and a tiny configuration trains and exports (tests/mini/mini_test.py).
wiser_python_test(mini_pretraining mini/mini_test.py mini_work 600)

# The corpus language's logical forms, arithmetic and counting facts (mini/language.py).
wiser_python_test(mini_language mini/language_test.py language_work 60)

# The scene facts reader and the pooling functions (mini/camera.py, mini/pooling.py).
wiser_python_test(mini_camera_pooling mini/camera_pooling_test.py camera_pooling_work 120)

# Clamped actions counted and shown, the label from the metadata, what `report` prints, the
# instruction in episodes.csv, the site's deviation tags (tests/python/clamp_report_test.py).
wiser_python_test(python_clamp_report python/clamp_report_test.py clamp_report_work 600)
# Input/output adapters: DROID and LIBERO keys, square images, gripper signs, the --adapter flags,
# check's out-of-range warning (tests/python/adapter_test.py).
wiser_python_test(python_adapters python/adapter_test.py adapters_work 600)

# The Python module wiser (python/, docs/python.md), imported from build/python as a user does.
# Not in sanitizer builds (scripts/sanitize.sh): an instrumented extension cannot be loaded into
# Debian's uninstrumented /usr/bin/python3 without preloading the sanitizer runtimes, whose leak
# checker would then report the interpreter's own allocations.
if(TARGET _wiser AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize=")
  set(wiser_module_environment PYTHONDONTWRITEBYTECODE=1
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}:${PROJECT_SOURCE_DIR}/policies/python")
  foreach(name module evaluate)
    add_test(NAME python_wiser_${name}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/wiser_${name}_test.py
                     $<TARGET_FILE:wiser> ${CMAKE_CURRENT_BINARY_DIR}/wiser_${name}_work)
    set_tests_properties(python_wiser_${name} PROPERTIES TIMEOUT 600 LABELS python
                         ENVIRONMENT "${wiser_module_environment}")
  endforeach()
endif()

# The second robot over the socket: an xArm6 run of an external policy (two tasks), replay, the
# robot guard of replay and resume, --robot bogus (tests/python/xarm6_socket_test.py).
wiser_python_test(python_xarm6_socket python/xarm6_socket_test.py xarm6_socket_work 600)
