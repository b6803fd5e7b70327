#include "internal/workers.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

namespace formation::internal {

// The arena, and TBB's process-wide thread limit raised to it while it
// lives (TBB's default, the cores less one workers, would leave threads
// beyond the cores idle).
struct Workers::Arena {
  explicit Arena(int threads)
      : limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads)), arena(threads) {}
  tbb::global_control limit;
  tbb::task_arena arena;
};

Workers::Workers(int threads) : threads_(threads < 1 ? 1 : threads) {
  if (threads_ > 1) arena_ = std::make_unique<Arena>(threads_);
}

Workers::~Workers() = default;

void Workers::For(int n, int grain, const std::function<void(int, int, int)>& body) {
  if (n <= 0) return;
  if (!arena_ || n <= grain) {
    body(0, n, 0);
    return;
  }
  arena_->arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, n, grain > 0 ? grain : 1),
        [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end(), tbb::this_task_arena::current_thread_index()); },
        tbb::simple_partitioner());
  });
}

}  // namespace formation::internal
