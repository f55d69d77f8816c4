// Progress as the passes tell it (internal): on the thread that called learn.
#pragma once

#include <cstddef>
#include <string_view>
#include <thread>

#include "critter/learn.hpp"

namespace critter::detail {

// Progress told on the thread that called learn (see Progress), though the passes read their
// chunks on whichever of their threads is free: calls from the others are dropped (the next call
// from this thread counts their steps too), and end() tells the steps of the whole pass, unless
// that was the last told.
class CallerProgress {
 public:
  explicit CallerProgress(const Progress& progress)
      : progress_(progress), caller_(std::this_thread::get_id()) {}
  explicit operator bool() const { return static_cast<bool>(progress_); }
  void operator()(std::string_view stage, std::size_t done, std::size_t total) {
    if (!progress_ || std::this_thread::get_id() != caller_) return;
    progress_(stage, done, total);
    told_ = done;
  }
  void end(std::string_view stage, std::size_t done, std::size_t total) {
    if (progress_ && done != told_) operator()(stage, done, total);
  }

 private:
  Progress progress_;
  std::thread::id caller_;
  std::size_t told_ = 0;  // the steps last told (on the caller's thread alone)
};

}  // namespace critter::detail
