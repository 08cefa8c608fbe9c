# Per-target include directories, so that CMake enforces the dependency order
# (common <- runs, scenes <- tasks <- policies <- benchmark; reports <- runs):
# a target can include another library's headers only by linking it.
#
# wiser_headers(TARGET [HEADERS h...]) links the target's own headers into
# ${PROJECT_BINARY_DIR}/include/TARGET/<path from the source root> and puts
# that folder (only) on the target's PUBLIC include path, so sources keep
# writing #include "scenes/world.h". A target's headers are the .h beside each
# of its .cc files, plus HEADERS (header-only files, relative to the calling
# folder). Re-run on every configure, so a renamed or added file is picked up.
function(wiser_headers target)
  cmake_parse_arguments(ARG "" "" "HEADERS" ${ARGN})
  get_target_property(sources ${target} SOURCES)
  get_target_property(source_dir ${target} SOURCE_DIR)
  set(headers)
  foreach(header ${ARG_HEADERS})
    list(APPEND headers ${source_dir}/${header})
  endforeach()
  foreach(source ${sources})
    if(source MATCHES "\\.cc$" AND NOT IS_ABSOLUTE ${source})
      string(REGEX REPLACE "\\.cc$" ".h" header ${source_dir}/${source})
      if(EXISTS ${header})
        list(APPEND headers ${header})
      endif()
    endif()
  endforeach()
  set(view ${PROJECT_BINARY_DIR}/include/${target})
  file(REMOVE_RECURSE ${view})
  foreach(header ${headers})
    file(RELATIVE_PATH relative ${PROJECT_SOURCE_DIR} ${header})
    get_filename_component(folder ${view}/${relative} DIRECTORY)
    file(MAKE_DIRECTORY ${folder})
    file(CREATE_LINK ${header} ${view}/${relative} SYMBOLIC)
  endforeach()
  target_include_directories(${target} PUBLIC ${view})
endfunction()
