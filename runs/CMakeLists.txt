# wiser_runs: run folders, read and written through one library: the typed
# episode record, the run header, the reader (torn lines, duplicates,
# attempts) and the writer, media names, and the one Counts of Grasp / Reach /
# Success with Wilson intervals. No simulator: nlohmann_json and wiser_common.
add_library(wiser_runs json_fields.cc episode_record.cc run_header.cc run_folder.cc rates.cc
  counts.cc)
target_link_libraries(wiser_runs PUBLIC wiser_common nlohmann_json::nlohmann_json)
wiser_headers(wiser_runs)
