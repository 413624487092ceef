#pragma once
// A one-line progress bar on standard error: drawn only on a terminal and not with
// --quiet, redrawn at most ten times a second so it costs nothing measurable.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

namespace clothcmp {

class ProgressBar {
 public:
  ProgressBar(std::string label, std::int64_t total, bool enabled);
  ~ProgressBar();
  void update(std::int64_t done);
  void finish();

  // True when standard error is a terminal.
  static bool terminal();

 private:
  void draw(std::int64_t done);

  std::string label_;
  std::int64_t total_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

// A bar for work done on other threads: workers add to done(), and a thread of its own
// redraws the bar ten times a second until the object is destroyed, which finishes it.
class ProgressThread {
 public:
  ProgressThread(std::string label, std::int64_t total, bool enabled);
  ~ProgressThread();
  ProgressThread(const ProgressThread&) = delete;
  ProgressThread& operator=(const ProgressThread&) = delete;

  std::atomic<std::int64_t>& done() { return done_; }

 private:
  ProgressBar bar_;
  std::atomic<std::int64_t> done_{0};
  std::atomic<bool> stop_{false};
  std::thread drawer_;
};

}  // namespace clothcmp
