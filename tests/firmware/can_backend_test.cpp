// CanBackend over an in-process VirtualCanLink with the simulated MIT drives (CanPlant): tracking, then the plant goes silent.
#include "sslbpinn/firmware/can_backend.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <thread>

#include "sslbpinn/firmware/control_loop.hpp"
#include "sslbpinn/sim_hal/can_plant.hpp"
#include "sslbpinn/sim_hal/virtual_can_bus.hpp"

namespace fw = sslbpinn::firmware;
namespace sim = sslbpinn::sim;
namespace hal = sslbpinn::hal;

TEST(CanBackend, PlantGoesSilentSafeStopWithinFiveTicks) {
  sim::VirtualCanLink link;
  fw::FwConfig cfg = fw::load_fw_config(std::string(SSLBPINN_FW_CONFIG_DIR) + "/fw-vcan-mit.toml");
  cfg.loop.duration = 2.0;
  cfg.loop.read_timeout = 0.5;
  cfg.safety.overrun_budget = 1000000;
  cfg.safety.stale_ticks = 3;
  cfg.telemetry.status = false;
  // The start from q0 = (0.4, -0.3) asks for more than an AK80-9 gives: the driver clamps to 18 N m.
  for (fw::JointConfig& j : cfg.joints) j.torque_max = 100.0;

  sim::CanPlantConfig pc;
  pc.protocol = hal::MotorProtocol::mit;
  pc.lockstep = true;
  pc.rate_hz = cfg.loop.rate;
  pc.stop_after_s = 0.3;  // plant time: 300 command rounds, then nothing
  ASSERT_EQ(sim::validate(pc), "");

  std::atomic<bool> quit{false};
  std::thread plant_thread([&] {
    sim::CanPlant plant(link.device(), pc);
    while (!quit.load()) {
      const std::int64_t now = hal::monotonic_now_ns();
      plant.service(now);
      link.device().wait_readable_until(std::min(plant.next_deadline_ns(now), now + 1'000'000));
    }
  });

  hal::Result<std::unique_ptr<fw::CanBackend>> backend = fw::CanBackend::create(link.host(), cfg, "");
  ASSERT_TRUE(backend.ok()) << backend.error().message;
  hal::MonotonicClock clock;
  auto loop = std::make_unique<fw::ControlLoop>(cfg, *backend.value(), clock);
  fw::WeightSet w;
  const fw::WeightCounts n = loop->weight_counts();
  w.M.assign(n.M, 0.1);
  w.C.assign(n.C, 0.1);
  w.F.assign(n.F, 0.1);
  loop->set_weights(w);
  ASSERT_TRUE(loop->enable()) << loop->supervisor().last_transition().text();
  fw::LoopRequests rq;
  loop->run(rq);
  quit = true;
  plant_thread.join();

  const fw::SafetySupervisor& s = loop->supervisor();
  // Silent drives cannot confirm the disable either: that is the stop's premise, so the state
  // stays safe-stop and the unconfirmed disable is logged.
  EXPECT_EQ(s.state(), fw::SupervisorState::safe_stop);
  EXPECT_EQ(fw::to_string(s.reason()), "stale feedback");
  EXPECT_EQ(s.last_transition().from, fw::SupervisorState::safe_stop);
  EXPECT_NE(s.last_transition().text().find("disable not confirmed"), std::string_view::npos)
      << s.last_transition().text();
  // The last tick with fresh feedback from both joints, and the tick of the stop.
  fw::TickRecord r;
  std::int64_t last_fresh = -1, ticks = 0;
  double max_e_tracking = 0.0;
  while (loop->ticks().pop(r)) {
    ++ticks;
    if (r.stale_mask == 0) last_fresh = r.tick;
    if (r.stepped && r.t > 0.2 && r.stale_mask == 0) max_e_tracking = std::max(max_e_tracking, std::hypot(r.e[0], r.e[1]));
  }
  const std::int64_t stop_tick = loop->tick_count() - 1;  // the stop ends the run (on_safe_stop = "exit")
  EXPECT_GT(last_fresh, 250);  // it ran for real before the plant went silent
  EXPECT_LE(stop_tick - last_fresh, 5) << "last fresh tick " << last_fresh << ", stop at " << stop_tick;
  EXPECT_LT(max_e_tracking, 0.6);
  EXPECT_LT(ticks, 1000);  // stopped long before the 2 s duration
  // The stop on an in-process bus: nothing to flush, and the loop said so.
  EXPECT_NE(loop->stop_log().find("no interface queue"), std::string::npos) << loop->stop_log();
}
