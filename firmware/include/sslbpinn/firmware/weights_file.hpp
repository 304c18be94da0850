// SPDX-License-Identifier: Apache-2.0
// Network weights as a TOML file: a [weights] table with arrays M, C, F (and G) in theta order.
//
// theta = [vec(v_0); ...; vec(v_k)], column-major, as core::TanhNet lays it out. Values are
// written with 17 significant digits, so reading a written file gives back the same doubles.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "sslbpinn/core/controller_config.hpp"
#include "sslbpinn/firmware/config_error.hpp"
#include "sslbpinn/firmware/network_shape.hpp"

namespace sslbpinn::firmware {

struct WeightSet {
  std::vector<double> M, C, F;
  std::vector<double> G;  // empty when the controller has no gravity network
};

// How many values each array must have (kappa of each network); G = 0 means "no G array".
struct WeightCounts {
  std::size_t M = 0, C = 0, F = 0, G = 0;
};

// The largest weights file read: networks of a few thousand parameters take about 25 bytes each
// (100 KB); far more is not a weights file (or is /dev/zero).
inline constexpr std::size_t kMaxWeightsFileBytes = std::size_t{16} << 20;

// The file's text; `comment` lines (without '#') go on top, e.g. where the weights came from.
[[nodiscard]] std::string format_weights(const WeightSet& w, std::string_view comment = {});
// Replaces `file` atomically (output_file.hpp): a failed write leaves the previous file intact.
void write_weights(const std::filesystem::path& file, const WeightSet& w, std::string_view comment = {});

// Throws ConfigError naming the file, the key (weights.M, ...) and the expected count.
[[nodiscard]] WeightSet parse_weights(std::string_view text, const std::string& source, const WeightCounts& expected);
// Refuses files over kMaxWeightsFileBytes.
[[nodiscard]] WeightSet read_weights(const std::filesystem::path& file, const WeightCounts& expected);

// Initial weights must lie where the controller's projection keeps them: every value finite and
// |theta_i| <= projection.theta_bar_i for each network i (M, C, F; G with gravity_net), allowing
// 1e-12 relative for the rounding of the controller's own radial clip (so its saved weights pass).
// Throws ConfigError naming `source`, the network (weights.M[7] for a non-finite value), the norm
// and the bound.
void check_within_projection(const WeightSet& w, const core::ControllerOptions& controller,
                             const std::string& source);

// The counts of the controller for `joints` joints (1..8) with networks of `shape` (the paper's
// shape without it); G = 0 without gravity_net.
[[nodiscard]] WeightCounts weight_counts(int joints, bool gravity_net, const NetworkShape& shape) noexcept;
[[nodiscard]] WeightCounts weight_counts(int joints, bool gravity_net) noexcept;

// Initial weights U(-bound, bound) from std::mt19937_64(seed), drawn in the order M, C, F, G (G
// always drawn, so M, C, F do not depend on gravity_net; kept only with gravity_net). Each value
// is -bound + 2 bound u with u = (engine() >> 11) 2^-53, the same on every standard library
// (std::uniform_real_distribution is not).
[[nodiscard]] WeightSet draw_initial_weights(std::uint64_t seed, double bound, int joints, bool gravity_net,
                                             const NetworkShape& shape);
[[nodiscard]] WeightSet draw_initial_weights(std::uint64_t seed, double bound, int joints, bool gravity_net);

}  // namespace sslbpinn::firmware
