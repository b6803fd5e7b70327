// The interleaved timing that measures a ratio of two steppers in one run
// (engine against bare Bullet, against MuJoCo, the project's tick against a
// minimal loop): blocks of steps alternate, so machine noise hits both alike.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

namespace formation::bench {

// Times a and b in one run: each benchmark iteration runs `block` steps of
// a, then `block` of b, so machine noise hits both alike. The iteration time
// reported is a's (use with UseManualTime()).
struct Interleaved {
  double median_ratio = 0.0;  // median over blocks of a's time / b's
  double total_ratio = 0.0;   // a's total time / b's
  double a_seconds = 0.0, b_seconds = 0.0;
};
template <class A, class B>
Interleaved Interleave(benchmark::State& state, int block, A&& step_a, B&& step_b) {
  using Clock = std::chrono::steady_clock;
  Interleaved r;
  std::vector<double> ratios;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    for (int k = 0; k < block; ++k) step_a();
    const auto t1 = Clock::now();
    for (int k = 0; k < block; ++k) step_b();
    const auto t2 = Clock::now();
    const double da = std::chrono::duration<double>(t1 - t0).count();
    const double db = std::chrono::duration<double>(t2 - t1).count();
    r.a_seconds += da;
    r.b_seconds += db;
    ratios.push_back(da / db);
    state.SetIterationTime(da);
  }
  if (ratios.empty()) return r;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  r.median_ratio = ratios[ratios.size() / 2];
  r.total_ratio = r.a_seconds / r.b_seconds;
  return r;
}

// The counters of an interleaved run of n robots in blocks of `block`
// steps: `ratio` (median block, and _total), each side's robot steps per
// second (a_robot_steps_per_s, b_...) and the robots.
inline void SetInterleaved(benchmark::State& state, const Interleaved& t, int block, int n, const std::string& ratio,
                           const std::string& a, const std::string& b) {
  const double steps = static_cast<double>(state.iterations()) * block * n;
  state.counters[ratio] = t.median_ratio;
  state.counters[ratio + "_total"] = t.total_ratio;
  state.counters[a + "_robot_steps_per_s"] = steps / t.a_seconds;
  state.counters[b + "_robot_steps_per_s"] = steps / t.b_seconds;
  state.counters["robots"] = n;
}

}  // namespace formation::bench
