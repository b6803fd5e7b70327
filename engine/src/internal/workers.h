// Internal to formation_engine_bullet: the threads one world steps on.
//
// A world with `threads` > 1 runs its per-robot and per-island work as
// parallel loops on a TBB arena of that many threads; with 1 it runs the
// same loop bodies in order on the caller's thread. Loop bodies are handed
// a slot, the index of the thread running them, in [0, size()), for
// scratch memory of their own; what they compute must not depend on it.
#pragma once

#include <functional>
#include <memory>

namespace formation::internal {

class Workers {
 public:
  explicit Workers(int threads);  // threads >= 1
  ~Workers();
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  int size() const { return threads_; }

  // Calls body(begin, end, slot) over [0, n) in ranges of about `grain`
  // items (one range [0, n) with one thread), and returns when all are done.
  void For(int n, int grain, const std::function<void(int begin, int end, int slot)>& body);

 private:
  struct Arena;
  int threads_;
  std::unique_ptr<Arena> arena_;
};

}  // namespace formation::internal
