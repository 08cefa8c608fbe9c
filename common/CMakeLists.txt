# wiser_common: what every library shares and none owns: durable and atomic
# file writes, the worker pools (ParallelFor in threads, ProcessParallelFor in
# forked processes, WorkerThreads that stay for many short rounds), digests, small text and number helpers. The standard
# library, Boost.Asio (header-only) and libcrypto, all private: the headers
# include none of them.
add_library(wiser_common file_io.cc text.cc numeric.cc digest.cc parallel_for.cc process_pool.cc
            worker_threads.cc interrupts.cc
            ${CMAKE_CURRENT_BINARY_DIR}/revision.cc)

# The revision stamp (common/revision.h): regenerated at every build, the file
# rewritten only when the text changes, so a new commit or a dirty tree
# recompiles revision.cc alone and a fresh copy without git builds ("unknown").
add_custom_target(wiser_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/revision.cc -P ${PROJECT_SOURCE_DIR}/cmake/revision.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/revision.cc
  COMMENT "Stamping the git revision"
  VERBATIM)
add_dependencies(wiser_common wiser_revision)
target_link_libraries(wiser_common PRIVATE Boost::boost Threads::Threads OpenSSL::Crypto)
wiser_headers(wiser_common HEADERS stopwatch.h revision.h)
