# Fuzz targets (one libFuzzer entry point per decoder that reads untrusted
# bytes) and their committed seed corpus in corpus/<target>/.
#
# Every build: each target is linked with corpus_main.cc and replays its
# corpus once under CTest (fuzz_corpus.<target>), so seeds and crash
# reproducers added to the corpus stay regression tests.
# -DWISER_FUZZ=ON with clang (scripts/fuzz.sh): <target>_fuzz binaries built
# with libFuzzer, ASan and UBSan, from sources compiled here with coverage
# instrumentation (the project's libraries are not instrumented).
set(WISER_FUZZ_TARGETS msgpack ndarray ws_server ws_client http_response catalog asset_pack)
set(WISER_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

# What each target's harness needs: the instrumented copies of our sources in
# a fuzz build, the project's libraries otherwise.
function(wiser_fuzz_deps target kind)
  if(kind STREQUAL "catalog" OR kind STREQUAL "asset_pack")
    set(lib tasks)
  elseif(kind STREQUAL "http_response")
    set(lib "")  # header-only (policies/scoring/http/http_answer_reader.h)
  else()
    set(lib transport)
  endif()
  if(lib)
    if(WISER_FUZZ)
      target_link_libraries(${target} PRIVATE wiser_fuzz_${lib})
    else()
      target_link_libraries(${target} PRIVATE wiser_${lib})
    endif()
  endif()
  target_link_libraries(${target} PRIVATE Boost::boost Threads::Threads)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
endfunction()

if(NOT WISER_FUZZ)
  foreach(kind ${WISER_FUZZ_TARGETS})
    add_executable(${kind}_corpus ${kind}_fuzz.cc corpus_main.cc)
    wiser_fuzz_deps(${kind}_corpus ${kind})
    add_test(NAME fuzz_corpus.${kind} COMMAND ${kind}_corpus ${WISER_FUZZ_CORPUS}/${kind})
    set_tests_properties(fuzz_corpus.${kind} PROPERTIES TIMEOUT 120 LABELS fuzz)
  endforeach()
  return()
endif()

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "WISER_FUZZ needs clang (libFuzzer), e.g. -DCMAKE_CXX_COMPILER=clang++-14 "
                      "-DCMAKE_C_COMPILER=clang-14; this build uses ${CMAKE_CXX_COMPILER_ID}")
endif()
set(fuzz_compile -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g -O1)
set(fuzz_link -fsanitize=fuzzer,address,undefined)

add_library(wiser_fuzz_transport STATIC
  ${PROJECT_SOURCE_DIR}/policies/transport/msgpack_value.cc
  ${PROJECT_SOURCE_DIR}/policies/transport/ndarray.cc
  ${PROJECT_SOURCE_DIR}/policies/transport/websocket.cc
  ${PROJECT_SOURCE_DIR}/policies/transport/websocket_server.cc)
target_include_directories(wiser_fuzz_transport PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(wiser_fuzz_transport PRIVATE msgpackc-cxx Boost::boost Threads::Threads)

add_library(wiser_fuzz_tasks STATIC
  ${PROJECT_SOURCE_DIR}/tasks/catalog.cc
  ${PROJECT_SOURCE_DIR}/tasks/asset_pack.cc
  ${PROJECT_SOURCE_DIR}/common/text.cc)
target_include_directories(wiser_fuzz_tasks PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(wiser_fuzz_tasks PRIVATE WISER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(wiser_fuzz_tasks PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp)
foreach(lib wiser_fuzz_transport wiser_fuzz_tasks)
  target_compile_options(${lib} PRIVATE ${fuzz_compile})
endforeach()

add_custom_target(fuzz_targets)
foreach(kind ${WISER_FUZZ_TARGETS})
  add_executable(${kind}_fuzz ${kind}_fuzz.cc)
  wiser_fuzz_deps(${kind}_fuzz ${kind})
  target_compile_options(${kind}_fuzz PRIVATE ${fuzz_compile})
  target_link_options(${kind}_fuzz PRIVATE ${fuzz_link})
  add_dependencies(fuzz_targets ${kind}_fuzz)
endforeach()
