# wiser_common: what every library shares and none owns: durable and atomic
# file writes, the worker pools (ParallelFor in threads, ProcessParallelFor in
# forked processes), digests, small text and number helpers. The standard
# library, Boost.Asio (header-only) and libcrypto, all private: the headers
# include none of them.
add_library(wiser_common file_io.cc text.cc numeric.cc digest.cc parallel_for.cc process_pool.cc)
target_link_libraries(wiser_common PRIVATE Boost::boost Threads::Threads OpenSSL::Crypto)
wiser_headers(wiser_common HEADERS stopwatch.h)
