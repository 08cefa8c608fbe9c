#include "common/parallel_for.h"

#include <algorithm>
#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <exception>
#include <mutex>

namespace wiser::common {

void OnEachWorker(int workers, const std::function<void(int worker)>& body) {
  workers = std::max(workers, 1);
  std::mutex mutex;  // guards first_error
  std::exception_ptr first_error;
  const auto run = [&](int worker) {
    try {
      body(worker);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!first_error) first_error = std::current_exception();
    }
  };
  if (workers == 1) {
    run(0);  // no thread for a single worker
  } else {
    boost::asio::thread_pool pool(static_cast<std::size_t>(workers));
    for (int w = 0; w < workers; ++w) boost::asio::post(pool, [&run, w] { run(w); });
    pool.join();
  }
  if (first_error) std::rethrow_exception(first_error);
}

void ParallelFor(std::size_t count, int jobs,
                 const std::function<void(int worker, std::size_t item)>& body,
                 const std::atomic<bool>* stop) {
  if (count == 0) return;
  const int workers = static_cast<int>(std::min<std::size_t>(std::max(jobs, 1), count));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  OnEachWorker(workers, [&](int worker) {
    while (!failed && (stop == nullptr || !*stop)) {
      const std::size_t item = next.fetch_add(1);
      if (item >= count) return;
      try {
        body(worker, item);
      } catch (...) {
        failed = true;
        throw;
      }
    }
  });
}

}  // namespace wiser::common
