// A minimal work-sharing loop on std::thread for the render layer: tasks are taken from an
// atomic counter, so uneven tasks (row bands with more or fewer triangles) balance themselves.
// Why not OpenMP / TBB: neither is in the dependency set, and the render layer needs nothing
// more than this.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace texture::render_detail {

inline int worker_count(int requested, int tasks) {
  int n = requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
  n = std::max(1, std::min(n, 64));
  return std::max(1, std::min(n, tasks));
}

// Calls task(i) for i in [0, count), on up to `threads` threads (0 = all cores). The first
// exception thrown by a task is rethrown here after every thread has stopped.
inline void parallel_for(int count, int threads, const std::function<void(int)>& task) {
  if (count <= 0) return;
  const int n = worker_count(threads, count);
  if (n == 1) {
    for (int i = 0; i < count; ++i) task(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (int i = next.fetch_add(1); i < count; i = next.fetch_add(1)) {
      try {
        task(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(count);
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(n - 1);
  for (int t = 1; t < n; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace texture::render_detail
