// deepsig: the channel-parallel training loop shared by MultiChannelEncoder and Model.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/learn/rbm.hpp"
#include "deepsig/learn/stack.hpp"

DEEPSIG_BEGIN_NAMESPACE
namespace detail {

// Calls train_one(c, callback) for every channel c in [0, count), on up to `threads` threads
// (at most one per channel). `callback` serializes calls to `progress`; once it (or a failing
// channel) asks to stop, channels not yet started are skipped and report stopped. The first
// exception of any channel is rethrown after every thread has joined. Returns the reports of
// every channel, in channel order.
template <class TrainOne>
std::vector<StackTrainReport> train_channels(std::size_t count, unsigned threads, const ProgressCallback& progress,
                                             TrainOne&& train_one) {
  std::vector<StackTrainReport> reports(count);
  std::vector<std::exception_ptr> errors(count);
  std::mutex callback_mutex;
  std::atomic<bool> stop{false};
  const ProgressCallback serialized = [&](const EpochStats& s) {
    std::lock_guard<std::mutex> lock(callback_mutex);
    if (stop.load()) return false;
    if (progress && !progress(s)) {
      stop.store(true);
      return false;
    }
    return true;
  };
  auto run = [&](std::size_t c) {
    try {
      if (stop.load()) {
        reports[c].stopped = true;
        return;
      }
      reports[c] = train_one(c, serialized);
    } catch (...) {
      errors[c] = std::current_exception();
      stop.store(true);
    }
  };
  const unsigned workers = static_cast<unsigned>((std::min)(count, static_cast<std::size_t>((std::max)(threads, 1u))));
  if (workers <= 1) {
    for (std::size_t c = 0; c < count; ++c) run(c);
  } else {
    std::atomic<std::size_t> next{0};
    std::vector<std::jthread> pool;
    pool.reserve(workers);
    for (unsigned w = 0; w < workers; ++w) {
      pool.emplace_back([&] {
        for (std::size_t c = next++; c < count; c = next++) run(c);
      });
    }
  }  // jthreads join here
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return reports;
}

}  // namespace detail
DEEPSIG_END_NAMESPACE
