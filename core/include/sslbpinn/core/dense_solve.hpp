// SPDX-License-Identifier: Apache-2.0
// In-place LU solve with partial pivoting over caller-owned storage (no heap, any size).
#pragma once

#include <cmath>
#include <utility>

namespace sslbpinn::core {

// Solves A x = b for column-major n x n A; A is overwritten by its factors and b by x.
// Returns false when a pivot is exactly zero (singular system), leaving b unspecified.
inline bool lu_solve_in_place(double* a, double* b, int n) noexcept {
  for (int k = 0; k < n; ++k) {
    int p = k;
    double best = std::abs(a[k + k * n]);
    for (int i = k + 1; i < n; ++i) {
      const double v = std::abs(a[i + k * n]);
      if (v > best) {
        best = v;
        p = i;
      }
    }
    if (best == 0.0) return false;
    if (p != k) {
      for (int j = 0; j < n; ++j) std::swap(a[k + j * n], a[p + j * n]);
      std::swap(b[k], b[p]);
    }
    const double inv = 1.0 / a[k + k * n];
    for (int i = k + 1; i < n; ++i) a[i + k * n] *= inv;
    for (int j = k + 1; j < n; ++j) {
      const double akj = a[k + j * n];
      if (akj == 0.0) continue;
      for (int i = k + 1; i < n; ++i) a[i + j * n] -= a[i + k * n] * akj;
    }
  }
  for (int i = 1; i < n; ++i)
    for (int j = 0; j < i; ++j) b[i] -= a[i + j * n] * b[j];
  for (int i = n - 1; i >= 0; --i) {
    for (int j = i + 1; j < n; ++j) b[i] -= a[i + j * n] * b[j];
    b[i] /= a[i + i * n];
  }
  return true;
}

}  // namespace sslbpinn::core
