// SPDX-License-Identifier: Apache-2.0
// Rows of the scaling benchmark, compiled apart from the others (scaling_rows.hpp).
#include "scaling_rows.hpp"

namespace sslbpinn::bench {
template Row time_step<2, 16>();
template Row time_step<2, 32>();
template Row time_step<6, 16>();
template Row time_step<6, 32>();
}  // namespace sslbpinn::bench
