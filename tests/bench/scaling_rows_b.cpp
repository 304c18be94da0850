// SPDX-License-Identifier: Apache-2.0
// Rows of the scaling benchmark, compiled apart from the others (scaling_rows.hpp).
#include "scaling_rows.hpp"

namespace sslbpinn::bench {
template Row time_step<6, 7>();
template Row time_step<7, 7>();
}  // namespace sslbpinn::bench
