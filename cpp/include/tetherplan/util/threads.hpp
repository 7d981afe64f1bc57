// Work shared out over threads within one call of the core.
#pragma once

#include <exception>
#include <thread>
#include <vector>

namespace tetherplan {

// work(t) for every t in [0, threads): t = 0 on the calling thread, each
// other on a thread of its own, all joined before returning. An error
// thrown by any share is rethrown afterwards, the lowest t's first: with
// shares in order that is the error a serial pass would have met first.
template <typename Work>
void runOnThreads(int threads, Work&& work) {
  std::vector<std::exception_ptr> errors(threads > 0 ? threads : 0);
  auto share = [&](int t) {
    try {
      work(t);
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(share, t);
  if (threads > 0) share(0);
  for (auto& thread : pool) thread.join();
  for (const auto& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

}  // namespace tetherplan
