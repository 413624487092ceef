#include "compare/run/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace clothcmp {

ProgressBar::ProgressBar(std::string label, std::int64_t total, bool enabled)
    : label_(std::move(label)),
      total_(std::max<std::int64_t>(total, 1)),
      enabled_(enabled),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_ - std::chrono::seconds(1)) {}

ProgressBar::~ProgressBar() { finish(); }

bool ProgressBar::terminal() { return ::isatty(STDERR_FILENO) == 1; }

void ProgressBar::update(std::int64_t done) {
  if (!enabled_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(100) && done < total_) return;
  last_draw_ = now;
  draw(done);
}

void ProgressBar::draw(std::int64_t done) {
  constexpr int kWidth = 30;
  const double fraction = std::clamp(static_cast<double>(done) / total_, 0.0, 1.0);
  const int filled = static_cast<int>(fraction * kWidth);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double remaining = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%-18s [%s] %3d%%  %5.1fs elapsed, %5.1fs left ", label_.c_str(),
               bar.c_str(), static_cast<int>(fraction * 100.0), elapsed, remaining);
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (!enabled_ || finished_) return;
  draw(total_);
  std::fputc('\n', stderr);
  finished_ = true;
}

ProgressThread::ProgressThread(std::string label, std::int64_t total, bool enabled)
    : bar_(std::move(label), total, enabled) {
  if (!enabled) return;  // nothing to draw: no thread
  drawer_ = std::thread([this] {
    while (!stop_.load()) {
      bar_.update(done_.load());
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
}

ProgressThread::~ProgressThread() {
  stop_ = true;
  if (drawer_.joinable()) drawer_.join();
  bar_.finish();
}

}  // namespace clothcmp
