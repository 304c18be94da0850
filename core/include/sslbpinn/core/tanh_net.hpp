// SPDX-License-Identifier: Apache-2.0
// Fully connected tanh network with compile-time shapes: forward pass and its derivatives
// (conventions: docs/math.md, section 2).
//
//   Phi(x, theta) = v_K^T phi_K( ... v_1^T phi_1( v_0^T [x; 1] ) ),   phi_j(z) = [tanh(z); 1]
//
// theta = [vec(v_0); ...; vec(v_K)] (column-major). Two families of derivatives live here:
//  - the fast products the update laws need (J^T u by backprop, (dJ/dt)^T w as the forward-mode
//    tangent of that backprop, dPhi/dx xdot by forward mode), none of which forms a Jacobian;
//  - the literal explicit forms (J, dJ/dt, dPhi/dx via the P_j recursion), kept as the reference
//    the fast products are tested against.
#pragma once

#include <type_traits>

#include <Eigen/Core>

#include "sslbpinn/core/vector_tanh.hpp"

namespace sslbpinn::core {

// Where the bias node of a hidden layer sits.
enum class BiasNode {
  appended,  // Width tanh units plus a constant 1 (default: 7 + 1)
  inside     // Width - 1 tanh units plus the constant 1; the Width-th pre-activation is unused
};

template <int In, int Out, int Width = 7, int Hidden = 3, BiasNode Bias = BiasNode::appended,
          TanhKind Tanh = TanhKind::fast>
class TanhNet {
  static_assert(In > 0 && Out > 0 && Width > 1 && Hidden >= 1);

 public:
  static constexpr int kIn = In;
  static constexpr int kOut = Out;
  static constexpr int kWidth = Width;  // columns of each hidden weight matrix
  static constexpr int kHidden = Hidden;
  static constexpr int kUnits = Bias == BiasNode::appended ? Width : Width - 1;  // tanh units
  static constexpr int kPhi = kUnits + 1;  // hidden layer output incl. the bias entry
  static constexpr int kFirstSize = (In + 1) * Width;
  static constexpr int kMiddleSize = kPhi * Width;
  static constexpr int kLastSize = kPhi * Out;
  static constexpr int kParams = kFirstSize + (Hidden - 1) * kMiddleSize + kLastSize;

  using Input = Eigen::Matrix<double, In, 1>;
  using Output = Eigen::Matrix<double, Out, 1>;
  using Theta = Eigen::Matrix<double, kParams, 1>;
  using WeightJacobian = Eigen::Matrix<double, Out, kParams>;
  using InputJacobian = Eigen::Matrix<double, Out, In>;
  using Pre = Eigen::Matrix<double, Width, 1>;
  using Units = Eigen::Matrix<double, kUnits, 1>;
  using Phi = Eigen::Matrix<double, kPhi, 1>;
  using Aug = Eigen::Matrix<double, In + 1, 1>;

  // Offset of vec(v_j) inside theta.
  static constexpr int offset(int j) noexcept {
    return j == 0 ? 0 : kFirstSize + (j - 1) * kMiddleSize;
  }

  // Everything the forward pass leaves behind for the derivative sweeps.
  struct Cache {
    Aug x_aug;                                     // phi_0 = [x; 1]
    Eigen::Matrix<double, kPhi, Hidden> phi;       // column j-1: phi_j
    Eigen::Matrix<double, kUnits, Hidden> dtanh;   // column j-1: D_j = 1 - h_j^2
    Output y;
  };

  // Forward-mode tangent along (xdot, thetadot).
  struct Tangent {
    Aug x_aug;                                // [xdot; 0]
    Eigen::Matrix<double, kPhi, Hidden> phi;  // phidot_j (bias entry 0)
    Output y;                                 // d/dt Phi
  };

  // ---- views of the weight matrices inside theta ----
  using FirstMat = Eigen::Matrix<double, In + 1, Width>;
  using MiddleMat = Eigen::Matrix<double, kPhi, Width>;
  using LastMat = Eigen::Matrix<double, kPhi, Out>;

  // Any contiguous vector holding theta works (the controller pads its storage to whole SIMD
  // packets; the tail beyond kParams is never read or written here).
  template <typename V>
  static auto first(const V& th) noexcept { return Eigen::Map<const FirstMat>(th.data()); }
  template <typename V>
    requires(!std::is_const_v<V>)
  static auto first(V& th) noexcept { return Eigen::Map<FirstMat>(th.data()); }
  template <typename V>
  static auto middle(const V& th, int j) noexcept {
    return Eigen::Map<const MiddleMat>(th.data() + offset(j));
  }
  template <typename V>
    requires(!std::is_const_v<V>)
  static auto middle(V& th, int j) noexcept { return Eigen::Map<MiddleMat>(th.data() + offset(j)); }
  template <typename V>
  static auto last(const V& th) noexcept { return Eigen::Map<const LastMat>(th.data() + offset(Hidden)); }
  template <typename V>
    requires(!std::is_const_v<V>)
  static auto last(V& th) noexcept { return Eigen::Map<LastMat>(th.data() + offset(Hidden)); }

  // ---- forward ----
  template <typename TV>
  static const Output& forward(const TV& theta, const Input& x, Cache& c) noexcept {
    c.x_aug << x, 1.0;
    Pre z = first(theta).transpose() * c.x_aug;
    activate(z, c, 0);
    for (int j = 1; j < Hidden; ++j) {
      z.noalias() = middle(theta, j).transpose() * c.phi.col(j - 1);
      activate(z, c, j);
    }
    c.y.noalias() = last(theta).transpose() * c.phi.col(Hidden - 1);
    return c.y;
  }

  static Output forward(const Theta& theta, const Input& x) noexcept {
    Cache c;
    return forward(theta, x, c);
  }

  // The forward pass in pieces, so that a caller can advance several networks layer by layer
  // together: their tanh evaluations are independent and overlap in the pipeline.
  // pre_activation(j) is z_{j+1} from layer j's output (j = 0: the input, set c.x_aug first),
  // padded to kPhi rows; store_activation(h, j) files tanh(z_{j+1}) as layer j+1.
  template <typename TV>
  static Phi pre_activation(const TV& theta, const Cache& c, int j) noexcept {
    Phi z;
    if (j == 0) {
      z.template head<Width>() = first(theta).transpose() * c.x_aug;
    } else {
      z.template head<Width>().noalias() = middle(theta, j).transpose() * c.phi.col(j - 1);
    }
    z.template tail<kPhi - Width>().setZero();
    return z;
  }
  template <typename H>
  static void store_activation(const H& h, Cache& c, int j) noexcept {
    c.phi.col(j).template head<kUnits>() = h.template head<kUnits>();
    c.phi(kUnits, j) = 1.0;
    c.dtanh.col(j) = (1.0 - h.template head<kUnits>().array().square()).matrix();
  }
  template <typename TV>
  static const Output& output(const TV& theta, Cache& c) noexcept {
    c.y.noalias() = last(theta).transpose() * c.phi.col(Hidden - 1);
    return c.y;
  }

  // Forward-mode tangent of the pass cached in c, along (xdot, thetadot).
  // With thetadot = 0 its output is (dPhi/dx) xdot; with xdot = 0 it is J thetadot.
  template <typename TV>
  static void tangent(const TV& theta, const Cache& c, const Input& xdot,
                      const std::type_identity_t<TV>* thetadot, Tangent& t) noexcept {
    for (int j = 0; j < Hidden; ++j) tangent_layer(theta, c, xdot, thetadot, t, j);
    tangent_output(theta, c, thetadot, t);
  }
  // The same a layer at a time: layer j needs the forward pass's layer j in c (j = 0 .. Hidden - 1),
  // then the output.
  template <typename TV>
  static void tangent_layer(const TV& theta, const Cache& c, const Input& xdot,
                            const std::type_identity_t<TV>* thetadot, Tangent& t, int j) noexcept {
    Pre zdot;
    if (j == 0) {
      t.x_aug.template head<In>() = xdot;
      t.x_aug(In) = 0.0;
      zdot.noalias() = first(theta).transpose() * t.x_aug;
      if (thetadot != nullptr) zdot.noalias() += first(*thetadot).transpose() * c.x_aug;
    } else {
      zdot.noalias() = middle(theta, j).transpose() * t.phi.col(j - 1);
      if (thetadot != nullptr) {
        Pre part;
        part.noalias() = middle(*thetadot, j).transpose() * c.phi.col(j - 1);
        zdot += part;
      }
    }
    tangent_activate(zdot, c, t, j);
  }
  template <typename TV>
  static void tangent_output(const TV& theta, const Cache& c, const std::type_identity_t<TV>* thetadot,
                             Tangent& t) noexcept {
    t.y.noalias() = last(theta).transpose() * t.phi.col(Hidden - 1);
    if (thetadot != nullptr) {
      Output y_part;
      y_part.noalias() = last(*thetadot).transpose() * c.phi.col(Hidden - 1);
      t.y += y_part;
    }
  }

  // The two parts of the tangent along (xdot, thetadot) in one forward sweep: tx along (xdot, 0),
  // whose output is (dPhi/dx) xdot, and tw along (0, thetadot), whose output is J thetadot. Their
  // sum is tangent(theta, c, xdot, &thetadot); the loop-gain monitor needs them apart.
  template <typename TV>
  static void tangent_split(const TV& theta, const Cache& c, const Input& xdot, const TV& thetadot,
                            Tangent& tx, Tangent& tw) noexcept {
    for (int j = 0; j < Hidden; ++j) tangent_split_layer(theta, c, xdot, thetadot, tx, tw, j);
    tangent_split_output(theta, c, thetadot, tx, tw);
  }
  // The same a layer at a time, so that a caller can run it beside other sweeps: layer j needs the
  // forward pass's layer j in c (j = 0, 1, ..., Hidden - 1), then the output.
  template <typename TV>
  static void tangent_split_layer(const TV& theta, const Cache& c, const Input& xdot, const TV& thetadot,
                                  Tangent& tx, Tangent& tw, int j) noexcept {
    Pre zx, zw;
    if (j == 0) {
      tx.x_aug.template head<In>() = xdot;
      tx.x_aug(In) = 0.0;
      tw.x_aug.setZero();
      zx.noalias() = first(theta).transpose() * tx.x_aug;
      zw.noalias() = first(thetadot).transpose() * c.x_aug;
    } else {
      Pre part;
      zx.noalias() = middle(theta, j).transpose() * tx.phi.col(j - 1);
      zw.noalias() = middle(theta, j).transpose() * tw.phi.col(j - 1);
      part.noalias() = middle(thetadot, j).transpose() * c.phi.col(j - 1);
      zw += part;
    }
    split_activate(zx, zw, c, tx, tw, j);
  }
  template <typename TV>
  static void tangent_split_output(const TV& theta, const Cache& c, const TV& thetadot, Tangent& tx,
                                   Tangent& tw) noexcept {
    tx.y.noalias() = last(theta).transpose() * tx.phi.col(Hidden - 1);
    tw.y.noalias() = last(theta).transpose() * tw.phi.col(Hidden - 1);
    Output y_part;
    y_part.noalias() = last(thetadot).transpose() * c.phi.col(Hidden - 1);
    tw.y += y_part;
  }

  // ---- fast products ----

  // grad = J^T u (ordinary backprop), written block by block into grad.
  template <typename TV, typename GV>
  static void jacobian_transpose_times(const TV& theta, const Cache& c, const Output& u,
                                       GV& grad) noexcept {
    Backprop b;
    backprop_begin(theta, c, u, b, grad);
    for (int k = Hidden - 1; k >= 0; --k) backprop_layer(theta, c, k, b, grad);
  }
  // The same a layer at a time (k = Hidden - 1 down to 0 after begin), so that a caller can run
  // several networks' sweeps side by side.
  struct Backprop {
    Phi g;  // v_{k+1} e_{k+1}: the error arriving at layer k's output
    Pre e;
  };
  template <typename TV, typename GV>
  static void backprop_begin(const TV& theta, const Cache& c, const Output& u, Backprop& b, GV& grad) noexcept {
    last(grad).noalias() = c.phi.col(Hidden - 1) * u.transpose();
    b.g.noalias() = last(theta) * u;
  }
  template <typename TV, typename GV>
  static void backprop_layer(const TV& theta, const Cache& c, int k, Backprop& b, GV& grad) noexcept {
    backprop_units(b.g, c, k, b.e);
    if (k == 0) {
      first(grad).noalias() = c.x_aug * b.e.transpose();
    } else {
      middle(grad, k).noalias() = c.phi.col(k - 1) * b.e.transpose();
      b.g.noalias() = middle(theta, k) * b.e;
    }
  }

  // grad = J^T u + (dJ/dt)^T w, dJ/dt along the tangent t (computed by tangent()).
  // One reverse sweep carries the backprop of u, the backprop of w and the tangent of the latter:
  //   block_j = phi_j (e^u + edot^w)^T + phidot_j (e^w)^T.
  template <typename TV, typename GV>
  static void fused_adaptation_product(const TV& theta, const std::type_identity_t<TV>* thetadot,
                                       const Cache& c,
                                       const Tangent& t, const Output& u, const Output& w,
                                       GV& grad) noexcept {
    using Pair = Eigen::Matrix<double, Width, 2>;  // columns: e^u + edot^w propagated, e^w
    using PhiPair = Eigen::Matrix<double, kPhi, 2>;
    // At the output, e^u = u, e^w = w, edot^w = 0.
    last(grad).noalias() = c.phi.col(Hidden - 1) * u.transpose() + t.phi.col(Hidden - 1) * w.transpose();
    Eigen::Matrix<double, Out, 2> seed;
    seed << u, w;
    PhiPair g = last(theta) * seed;  // [v e^u, v e^w]
    Phi gdot = thetadot != nullptr ? Phi(last(*thetadot) * w) : Phi::Zero();  // vdot e^w + v edot^w
    Pair e;
    Pre ew_dot;
    for (int j = Hidden; j >= 1; --j) {
      const int k = j - 1;  // cache column of layer j
      // e_j = D_j (g)[:units];  edot_j = Ddot_j g^w + D_j gdot,  Ddot_j = -2 h_j hdot_j.
      const auto d = c.dtanh.col(k).array();
      const auto h = c.phi.col(k).template head<kUnits>().array();
      const auto hdot = t.phi.col(k).template head<kUnits>().array();
      e.setZero();
      ew_dot.setZero();
      e.template topRows<kUnits>() = (g.template topRows<kUnits>().array().colwise() * d).matrix();
      ew_dot.template head<kUnits>() =
          (-2.0 * h * hdot * g.col(1).template head<kUnits>().array() +
           d * gdot.template head<kUnits>().array()).matrix();
      // Combined left factor: e^u + edot^w.
      const Pre eu_plus = e.col(0) + ew_dot;
      if (k == 0) {
        first(grad).noalias() = c.x_aug * eu_plus.transpose() + t.x_aug * e.col(1).transpose();
      } else {
        middle(grad, k).noalias() =
            c.phi.col(k - 1) * eu_plus.transpose() + t.phi.col(k - 1) * e.col(1).transpose();
        g.noalias() = middle(theta, k) * e;
        gdot.noalias() = middle(theta, k) * ew_dot;
        if (thetadot != nullptr) gdot.noalias() += middle(*thetadot, k) * e.col(1);
      }
    }
  }

  // The fused product along tx + tw (tangent_split's two parts), grad = J^T u + (dJ/dt)^T w, and
  // from the same reverse sweep the weight part's alone, hv = (dJ/dt along tw)^T w, which is
  // H_w thetadot. The backprop of w is common to both and runs once.
  template <typename TV, typename GV>
  static void fused_adaptation_product_split(const TV& theta, const TV& thetadot, const Cache& c,
                                             const Tangent& tx, const Tangent& tw, const Output& u,
                                             const Output& w, GV& grad, GV& hv) noexcept {
    FusedSplit f;
    fused_split_begin(theta, thetadot, c, tx, tw, u, w, f, grad, hv);
    for (int k = Hidden - 1; k >= 0; --k) fused_split_layer(theta, thetadot, c, tx, tw, k, f, grad, hv);
  }
  // The same a layer at a time (k = Hidden - 1 down to 0 after begin).
  struct FusedSplit {
    Eigen::Matrix<double, kPhi, 2> g;  // [v e^u, v e^w] arriving at layer k's output
    Phi gdot_x, gdot_w;                // v edot^w along tx; vdot e^w + v edot^w along tw
    Eigen::Matrix<double, Width, 2> e;  // [e^u, e^w]
    Pre ew_dot_x, ew_dot_w;
  };
  template <typename TV, typename GV>
  static void fused_split_begin(const TV& theta, const TV& thetadot, const Cache& c, const Tangent& tx,
                                const Tangent& tw, const Output& u, const Output& w, FusedSplit& f, GV& grad,
                                GV& hv) noexcept {
    last(hv).noalias() = tw.phi.col(Hidden - 1) * w.transpose();
    last(grad).noalias() = c.phi.col(Hidden - 1) * u.transpose() + tx.phi.col(Hidden - 1) * w.transpose();
    last(grad) += last(hv);
    Eigen::Matrix<double, Out, 2> seed;
    seed << u, w;
    f.g.noalias() = last(theta) * seed;
    f.gdot_x.setZero();
    f.gdot_w.noalias() = last(thetadot) * w;
  }
  template <typename TV, typename GV>
  static void fused_split_layer(const TV& theta, const TV& thetadot, const Cache& c, const Tangent& tx,
                                const Tangent& tw, int k, FusedSplit& f, GV& grad, GV& hv) noexcept {
    // e = D g;  edot^w = Ddot g^w + D gdot,  Ddot = -2 h hdot.
    const auto d = c.dtanh.col(k).array();
    const auto h = c.phi.col(k).template head<kUnits>().array();
    const auto gw = f.g.col(1).template head<kUnits>().array();
    f.e.setZero();
    f.ew_dot_x.setZero();
    f.ew_dot_w.setZero();
    f.e.template topRows<kUnits>() = (f.g.template topRows<kUnits>().array().colwise() * d).matrix();
    f.ew_dot_x.template head<kUnits>() =
        (-2.0 * h * tx.phi.col(k).template head<kUnits>().array() * gw + d * f.gdot_x.template head<kUnits>().array())
            .matrix();
    f.ew_dot_w.template head<kUnits>() =
        (-2.0 * h * tw.phi.col(k).template head<kUnits>().array() * gw + d * f.gdot_w.template head<kUnits>().array())
            .matrix();
    const Pre eu_plus = f.e.col(0) + f.ew_dot_x;
    if (k == 0) {  // tw.x_aug = 0
      first(hv).noalias() = c.x_aug * f.ew_dot_w.transpose();
      first(grad).noalias() = c.x_aug * (eu_plus + f.ew_dot_w).transpose() + tx.x_aug * f.e.col(1).transpose();
    } else {
      middle(hv, k).noalias() = c.phi.col(k - 1) * f.ew_dot_w.transpose() + tw.phi.col(k - 1) * f.e.col(1).transpose();
      middle(grad, k).noalias() = c.phi.col(k - 1) * (eu_plus + f.ew_dot_w).transpose() +
                                  (tx.phi.col(k - 1) + tw.phi.col(k - 1)) * f.e.col(1).transpose();
      f.g.noalias() = middle(theta, k) * f.e;
      f.gdot_x.noalias() = middle(theta, k) * f.ew_dot_x;
      f.gdot_w.noalias() = middle(theta, k) * f.ew_dot_w;
      f.gdot_w.noalias() += middle(thetadot, k) * f.e.col(1);
    }
  }

  // ---- reference explicit forms (tests only; slow by design) ----

  static WeightJacobian weight_jacobian(const Theta& theta, const Input& x) noexcept {
    Cache c;
    forward(theta, x, c);
    WeightJacobian J;
    Eigen::Matrix<double, Out, Width> P;
    // Block K: I_out kron phi_K^T.
    place_kron(J, offset(Hidden), Eigen::Matrix<double, Out, Out>::Identity(), c.phi.col(Hidden - 1));
    P = last(theta).transpose() * activation_jacobian(c, Hidden - 1);
    for (int j = Hidden - 1; j >= 1; --j) {
      place_kron(J, offset(j), P, c.phi.col(j - 1));
      P = P * middle(theta, j).transpose() * activation_jacobian(c, j - 1);
    }
    place_kron(J, 0, P, c.x_aug);
    return J;
  }

  static InputJacobian input_jacobian(const Theta& theta, const Input& x) noexcept {
    Cache c;
    forward(theta, x, c);
    Eigen::Matrix<double, Out, Width> P = last(theta).transpose() * activation_jacobian(c, Hidden - 1);
    for (int j = Hidden - 1; j >= 1; --j) P = P * middle(theta, j).transpose() * activation_jacobian(c, j - 1);
    const Eigen::Matrix<double, Out, In + 1> full = P * first(theta).transpose();
    return full.template leftCols<In>();
  }

  // d/dt of the weight Jacobian along (xdot, thetadot): the tangent of the P_j recursion.
  static WeightJacobian weight_jacobian_dot(const Theta& theta, const Input& x, const Input& xdot,
                                            const Theta& thetadot) noexcept {
    Cache c;
    forward(theta, x, c);
    Tangent t;
    tangent(theta, c, xdot, &thetadot, t);
    WeightJacobian Jd = WeightJacobian::Zero();
    using PMat = Eigen::Matrix<double, Out, Width>;
    const Eigen::Matrix<double, Out, Out> I = Eigen::Matrix<double, Out, Out>::Identity();
    add_kron(Jd, offset(Hidden), I, t.phi.col(Hidden - 1));
    PMat P = last(theta).transpose() * activation_jacobian(c, Hidden - 1);
    PMat dP = last(thetadot).transpose() * activation_jacobian(c, Hidden - 1) +
              last(theta).transpose() * activation_jacobian_dot(c, t, Hidden - 1);
    for (int j = Hidden - 1; j >= 1; --j) {
      add_kron(Jd, offset(j), dP, c.phi.col(j - 1));
      add_kron(Jd, offset(j), P, t.phi.col(j - 1));
      const Eigen::Matrix<double, kPhi, Width> A = activation_jacobian(c, j - 1);
      const Eigen::Matrix<double, kPhi, Width> dA = activation_jacobian_dot(c, t, j - 1);
      const PMat nP = P * middle(theta, j).transpose() * A;
      dP = dP * middle(theta, j).transpose() * A + P * middle(thetadot, j).transpose() * A +
           P * middle(theta, j).transpose() * dA;
      P = nP;
    }
    add_kron(Jd, 0, dP, c.x_aug);
    add_kron(Jd, 0, P, t.x_aug);
    return Jd;
  }

 private:
  // tanh runs on the whole kPhi-long column (a full SIMD packet for 7 + 1), then the bias
  // entry is overwritten: cheaper than a 7-lane remainder loop.
  template <typename Z>
  static void activate(const Z& z, Cache& c, int j) noexcept {
    Phi zp;
    zp.template head<kUnits>() = z.template head<kUnits>();
    zp(kUnits) = 0.0;
    Phi h;
    apply_tanh<Tanh>(zp, h);
    h(kUnits) = 1.0;
    c.phi.col(j) = h;
    c.dtanh.col(j) = (1.0 - h.template head<kUnits>().array().square()).matrix();
  }

  template <typename Z>
  static void tangent_activate(const Z& zdot, const Cache& c, Tangent& t, int j) noexcept {
    t.phi.col(j).template head<kUnits>() =
        (c.dtanh.col(j).array() * zdot.template head<kUnits>().array()).matrix();
    t.phi(kUnits, j) = 0.0;
  }

  static void split_activate(const Pre& zx, const Pre& zw, const Cache& c, Tangent& tx, Tangent& tw,
                             int j) noexcept {
    const auto d = c.dtanh.col(j).array();
    tx.phi.col(j).template head<kUnits>() = (d * zx.template head<kUnits>().array()).matrix();
    tw.phi.col(j).template head<kUnits>() = (d * zw.template head<kUnits>().array()).matrix();
    tx.phi(kUnits, j) = 0.0;
    tw.phi(kUnits, j) = 0.0;
  }

  template <typename G>
  static void backprop_units(const G& g, const Cache& c, int k, Pre& e) noexcept {
    e.setZero();
    e.template head<kUnits>() = (c.dtanh.col(k).array() * g.template head<kUnits>().array()).matrix();
  }

  // d phi_j / d z_j: diag(D_j) with a zero row for the bias and a zero column for an unused unit.
  static Eigen::Matrix<double, kPhi, Width> activation_jacobian(const Cache& c, int k) noexcept {
    Eigen::Matrix<double, kPhi, Width> A = Eigen::Matrix<double, kPhi, Width>::Zero();
    for (int i = 0; i < kUnits; ++i) A(i, i) = c.dtanh(i, k);
    return A;
  }
  static Eigen::Matrix<double, kPhi, Width> activation_jacobian_dot(const Cache& c, const Tangent& t,
                                                                   int k) noexcept {
    Eigen::Matrix<double, kPhi, Width> A = Eigen::Matrix<double, kPhi, Width>::Zero();
    for (int i = 0; i < kUnits; ++i) A(i, i) = -2.0 * c.phi(i, k) * t.phi(i, k);
    return A;
  }

  // J(:, off + vec-index of (r, col)) = P(:, col) * phi(r): the block P (I kron phi^T).
  template <typename PM, typename V>
  static void place_kron(WeightJacobian& J, int off, const PM& P, const V& phi) noexcept {
    const int rows = static_cast<int>(phi.size());
    for (int col = 0; col < P.cols(); ++col)
      for (int r = 0; r < rows; ++r) J.col(off + col * rows + r) = P.col(col) * phi(r);
  }
  template <typename PM, typename V>
  static void add_kron(WeightJacobian& J, int off, const PM& P, const V& phi) noexcept {
    const int rows = static_cast<int>(phi.size());
    for (int col = 0; col < P.cols(); ++col)
      for (int r = 0; r < rows; ++r) J.col(off + col * rows + r) += P.col(col) * phi(r);
  }
};

}  // namespace sslbpinn::core
