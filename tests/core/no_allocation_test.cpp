// SPDX-License-Identifier: Apache-2.0
// The controller step allocates nothing: Eigen's runtime check and a counting global allocator.
#define EIGEN_RUNTIME_NO_MALLOC
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "sslbpinn/core/controller.hpp"
#include "sslbpinn/core/trajectory.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

// The replacement pair below is malloc/free underneath; GCC cannot see that once it inlines them.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

using namespace sslbpinn;

template <int N>
void run_without_allocation(core::ControllerConfig<N> cfg) {
  using Ctl = core::Controller<N>;
  static Ctl c;  // static storage, as firmware would hold it
  static typename Ctl::LoopSolveWorkspace ws;
  c.configure(cfg);
  c.attach_loop_solve_workspace(&ws);
  typename Ctl::Weights w;
  w.M.setConstant(0.1);
  w.C.setConstant(-0.05);
  w.F.setConstant(0.2);
  w.G.setConstant(0.01);
  c.reset(w);
  const core::PaperTrajectory<N> traj;
  core::JointState<N> m;
  const long before = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 2000; ++k) {
    const core::DesiredSample<N> d = traj.sample(k * 1e-3);
    const core::Vec<N> tau = c.step(m, d, 1e-3);
    m.q += 1e-3 * m.qd;
    m.qd += 1e-3 * (tau - m.qd);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(c.diagnostics().tau.allFinite());
  EXPECT_EQ(c.counters().loop_solve_unavailable, 0);
}

TEST(NoAllocation, SsLbPinnStep) { run_without_allocation<2>({}); }
TEST(NoAllocation, BaselineStep) {
  core::ControllerConfig<2> c;
  c.method = core::Method::baseline;
  run_without_allocation<2>(c);
}
TEST(NoAllocation, EveryAlgebraicLoopStrategyAndGravityNet) {
  core::ControllerConfig<2> c;
  c.gravity_net = true;
  c.algebraic_loop = core::AlgebraicLoop::fixed_point;
  run_without_allocation<2>(c);
  c.algebraic_loop = core::AlgebraicLoop::exact_solve;
  run_without_allocation<2>(c);
}
TEST(NoAllocation, ThreeJoints) { run_without_allocation<3>({}); }

TEST(NoAllocation, TheCounterSeesAnAllocation) {
  const long before = g_allocations.load();
  auto* p = new int(3);
  EXPECT_EQ(g_allocations.load() - before, 1);
  delete p;
}

}  // namespace
