#pragma once
// A one-line progress bar on standard error: drawn only on a terminal and not with
// --quiet, redrawn at most ten times a second so it costs nothing measurable.
#include <chrono>
#include <cstdint>
#include <string>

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

}  // namespace clothcmp
