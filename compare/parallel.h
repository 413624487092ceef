#pragma once
// Independent runs spread over threads: each task is one run from start to end, so the
// results do not depend on the thread count, only the wall time does.
#include <cstddef>
#include <functional>

namespace clothcmp {

// Runs task(0..count-1) on up to `threads` threads (at least one, at most one per task),
// tasks taken in index order; the first task's exception, by index, is rethrown after all
// have finished. A thread that cannot start is reported as std::system_error.
void parallel_tasks(std::size_t count, int threads, const std::function<void(std::size_t)>& task);

}  // namespace clothcmp
