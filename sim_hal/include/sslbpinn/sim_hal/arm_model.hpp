// SPDX-License-Identifier: Apache-2.0
// The simulated arm a configuration chooses ([plant] model): the paper's two-link arm or an N-link
// planar arm, behind one fixed-size model type per joint count.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

#include "sslbpinn/core/types.hpp"
#include "sslbpinn/sim_hal/planar_arm.hpp"
#include "sslbpinn/sim_hal/two_link_arm.hpp"

namespace sslbpinn::sim {

enum class ArmModelKind : std::uint8_t {
  two_link,  // the paper's arm in its parameter form (TwoLinkParameters)
  planar     // PlanarArm from per-link masses, lengths, inertias and friction
};

struct ArmModelConfig {
  ArmModelKind kind = ArmModelKind::two_link;
  TwoLinkParameters two_link{};
  std::vector<PlanarLink> links;  // planar: one per joint, from the base out
  [[nodiscard]] int joints() const noexcept {
    return kind == ArmModelKind::two_link ? 2 : static_cast<int>(links.size());
  }
};

inline constexpr std::size_t kMaxArmJoints = 8;

// Empty when the model is usable (M positive definite at every q, friction dissipative);
// otherwise names the parameter, its value and the allowed range.
[[nodiscard]] inline std::string validate(const ArmModelConfig& c) {
  char buf[200];
  const auto outside = [&](const char* what, double v, const char* allowed) {
    std::snprintf(buf, sizeof buf, "%s %g: allowed %s", what, v, allowed);
    return std::string(buf);
  };
  if (c.kind == ArmModelKind::two_link) {
    const TwoLinkParameters& p = c.two_link;
    const struct {
      const char* name;
      double v;
    } nonneg[] = {{"two-link p1", p.p1}, {"two-link p3", p.p3}, {"two-link fd1", p.fd1}, {"two-link fd2", p.fd2},
                  {"two-link fs1", p.fs1}, {"two-link fs2", p.fs2}};
    for (const auto& x : nonneg)
      if (!(x.v >= 0.0 && x.v <= 1e4)) return outside(x.name, x.v, "[0, 1e4]");
    if (!(p.p2 > 0.0 && p.p2 <= 1e4)) return outside("two-link p2", p.p2, "(0, 1e4]");
    if (!(std::abs(p.g1) <= 1e4)) return outside("two-link g1", p.g1, "[-1e4, 1e4]");
    if (!(std::abs(p.g2) <= 1e4)) return outside("two-link g2", p.g2, "[-1e4, 1e4]");
    // det M = p1 p2 - p2^2 - p3^2 cos^2(q2) at its smallest.
    if (!(p.p1 * p.p2 - p.p2 * p.p2 - p.p3 * p.p3 > 0.0)) {
      std::snprintf(buf, sizeof buf,
                    "two-link p1 %g, p2 %g, p3 %g: allowed p1 p2 - p2^2 - p3^2 > 0 (M positive definite)", p.p1,
                    p.p2, p.p3);
      return buf;
    }
    return {};
  }
  if (c.links.empty() || c.links.size() > kMaxArmJoints) {
    std::snprintf(buf, sizeof buf, "planar arm with %zu links: allowed 1..%zu", c.links.size(), kMaxArmJoints);
    return buf;
  }
  for (std::size_t i = 0; i < c.links.size(); ++i) {
    const PlanarLink& l = c.links[i];
    char com_allowed[48];
    std::snprintf(com_allowed, sizeof com_allowed, "[0, %g] m (the link's length)", l.length);
    // Every link's own inertia > 0 keeps M positive definite whatever the masses and levers.
    const struct {
      const char* name;
      double v, lo, hi;
      bool lo_open;
      const char* allowed;
    } f[] = {{"mass", l.mass, 0.0, 1e4, true, "(0, 1e4] kg"},
             {"length", l.length, 0.0, 100.0, true, "(0, 100] m"},
             {"com", l.com, 0.0, l.length, false, com_allowed},
             {"inertia", l.inertia, 0.0, 1e4, true, "(0, 1e4] kg m^2"},
             {"viscous", l.viscous, 0.0, 1e4, false, "[0, 1e4] N m s"},
             {"coulomb", l.coulomb, 0.0, 1e4, false, "[0, 1e4] N m"}};
    for (const auto& x : f)
      if (!((x.lo_open ? x.v > x.lo : x.v >= x.lo) && x.v <= x.hi)) {
        std::snprintf(buf, sizeof buf, "planar link %zu %s %g: allowed %s", i, x.name, x.v, x.allowed);
        return buf;
      }
  }
  return {};
}

// M, C, F, G (and Mdot) of the configured arm, for RigidBodySim. For N = 2 either model; for
// any other N the planar one.
template <int N>
class ArmModel {
 public:
  static constexpr int kJoints = N;
  using Vec = core::Vec<N>;
  using Mat = core::Mat<N>;

  // Precondition: config.joints() == N.
  explicit ArmModel(const ArmModelConfig& config) : kind_(config.kind) {
    if constexpr (N == 2) two_link_ = TwoLinkArm(config.two_link);
    typename PlanarArm<N>::Links l{};
    for (std::size_t i = 0; i < l.size() && i < config.links.size(); ++i) l[i] = config.links[i];
    planar_ = PlanarArm<N>(l);
  }

  [[nodiscard]] ArmModelKind kind() const noexcept { return kind_; }

  [[nodiscard]] Mat M(const Vec& q) const noexcept {
    if constexpr (N == 2)
      if (kind_ == ArmModelKind::two_link) return two_link_.M(q);
    return planar_.M(q);
  }
  [[nodiscard]] Mat C(const Vec& q, const Vec& qd) const noexcept {
    if constexpr (N == 2)
      if (kind_ == ArmModelKind::two_link) return two_link_.C(q, qd);
    return planar_.C(q, qd);
  }
  [[nodiscard]] Vec F(const Vec& qd) const noexcept {
    if constexpr (N == 2)
      if (kind_ == ArmModelKind::two_link) return two_link_.F(qd);
    return planar_.F(qd);
  }
  [[nodiscard]] Vec G(const Vec& q) const noexcept {
    if constexpr (N == 2)
      if (kind_ == ArmModelKind::two_link) return two_link_.G(q);
    return planar_.G(q);
  }
  [[nodiscard]] Mat M_dot(const Vec& q, const Vec& qd) const noexcept {
    if constexpr (N == 2)
      if (kind_ == ArmModelKind::two_link) return two_link_.M_dot(q, qd);
    return planar_.M_dot(q, qd);
  }

 private:
  struct NoTwoLink {};
  ArmModelKind kind_;
  [[no_unique_address]] std::conditional_t<N == 2, TwoLinkArm, NoTwoLink> two_link_{};
  PlanarArm<N> planar_{};
};

// The example three-link arm (three_link_arm()) as a configuration.
[[nodiscard]] inline ArmModelConfig three_link_arm_config() {
  ArmModelConfig c;
  c.kind = ArmModelKind::planar;
  const PlanarArm<3> a = three_link_arm();
  c.links.assign(a.links().begin(), a.links().end());
  return c;
}

}  // namespace sslbpinn::sim
