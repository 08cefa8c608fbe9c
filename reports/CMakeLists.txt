# wiser_reports: reads result files (run folders) and writes tables and the
# static site. Links no simulator: the run-folder library (wiser_runs),
# nlohmann_json and the standard library only.
set(WISER_REPORT_ASSETS
  ${CMAKE_CURRENT_SOURCE_DIR}/../web/style.css
  ${CMAKE_CURRENT_SOURCE_DIR}/../web/sort.js
  ${CMAKE_CURRENT_SOURCE_DIR}/../web/protocol.html
  ${CMAKE_CURRENT_SOURCE_DIR}/paper_reference.json)
set(WISER_REPORT_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cc)
add_custom_command(
  OUTPUT ${WISER_REPORT_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${WISER_REPORT_EMBEDDED} "-DINPUTS=${WISER_REPORT_ASSETS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${WISER_REPORT_ASSETS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the web assets and the paper reference table"
  VERBATIM)

add_library(wiser_reports
  run_data.cc
  failure_modes.cc
  run_summary.cc
  leaderboard.cc
  metric_text.cc
  report_formats.cc
  markdown_format.cc
  csv_format.cc
  json_format.cc
  tex_format.cc
  file_output.cc
  site_writer.cc
  ${WISER_REPORT_EMBEDDED})
target_link_libraries(wiser_reports PUBLIC wiser_runs nlohmann_json::nlohmann_json)
wiser_headers(wiser_reports HEADERS assets.h)
