// SPDX-License-Identifier: Apache-2.0
// Rows of the scaling benchmark, compiled apart from the others (scaling_rows.hpp).
#include "scaling_rows.hpp"

namespace sslbpinn::bench {
template Row time_step<1, 7>();
template Row time_step<2, 7>();
template Row time_step<3, 7>();
}  // namespace sslbpinn::bench
