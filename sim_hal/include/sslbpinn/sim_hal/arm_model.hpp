// The simulated arm a configuration chooses ([plant] model): the paper's two-link arm or an N-link
// planar arm, behind one fixed-size model type per joint count.
#pragma once

#include <cstddef>
#include <cstdint>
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
