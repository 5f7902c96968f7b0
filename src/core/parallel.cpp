#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace um {

std::size_t parallel_threads(std::size_t n, std::size_t threads) {
  const std::size_t hw = std::max(1u, std::thread::hardware_concurrency());
  return std::min<std::size_t>(threads ? threads : hw, std::max<std::size_t>(1, n));
}

void parallel_for(std::size_t n, std::size_t threads, const std::function<void(std::size_t)>& fn,
                  Progress& progress) {
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;        // guarded by done_mutex
  std::mutex done_mutex;
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n || stop.load()) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        stop.store(true);
        return;
      }
      // Counted and reported under one lock: otherwise a thread holding an older count can
      // report after another reported a newer one, and the progress goes backwards (it ended
      // below 100 % once in CI).
      std::lock_guard<std::mutex> lock(done_mutex);
      progress.advance(static_cast<double>(++done) / static_cast<double>(n));
    }
  };
  std::vector<std::thread> pool;
  const std::size_t count = parallel_threads(n, threads);
  for (std::size_t t = 1; t < count; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace um
