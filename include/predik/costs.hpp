// predik/costs.hpp — cost terms of the paper's §III with value and exact
// gradient, composable with weights.
//
// Configuration costs (functions of q only) share one interface:
//   S add(const ChainModel<S,N>&, const ChainData<S,N>& fk, const JointVector& q,
//         JointVector& grad) const;
// returns the weighted value l(q) and adds the weighted gradient ∂l/∂q to
// `grad` (`fk` holds forward kinematics at q, computed once by the caller and
// shared by all terms). They plug into the local baseline's nullspace term
// (local_ik.hpp, paper Eq. 2 with L = Σ c_i l_i) and into the predictive
// solver's stage cost (horizon.hpp).
#pragma once

#include <Eigen/Core>

#include "predik/chain.hpp"
#include "predik/config.hpp"

namespace predik {

/// The empty cost (minimum-norm IK when used as the local nullspace term).
struct NoCost {
  template <class S, int N>
  S add(const ChainModel<S, N>&, const ChainData<S, N>&, const Eigen::Matrix<S, N, 1>&,
        Eigen::Matrix<S, N, 1>&) const {
    return S(0);
  }
};

/// Joint-limit avoidance, paper Eq. (37) (after Chaumette–Marchand):
///   l_l = Σ_i (q_i − q̄_M,i)² / (q_M,i − q̄_M,i)²   if q_i > q̄_M,i
///         Σ_i (q_i − q̄_m,i)² / (q_m,i − q̄_m,i)²   if q_i < q̄_m,i,   0 else
/// with thresholds q̄ inside the limits; gradient paper Eq. (43).
template <class S, int N>
struct JointLimitCost {
  using JointVector = Eigen::Matrix<S, N, 1>;
  JointVector lower_threshold = JointVector::Constant(cst<S>(-1e30));  ///< q̄_m
  JointVector upper_threshold = JointVector::Constant(cst<S>(1e30));   ///< q̄_M
  JointVector inv_lower_span2 = JointVector::Zero();  ///< 1/(q_m − q̄_m)²
  JointVector inv_upper_span2 = JointVector::Zero();  ///< 1/(q_M − q̄_M)²
  S weight = S(1);

  /// Thresholds at centre ± fraction · half-range of the model's limits
  /// (scenarios.md: fraction 0.9). Joints with a non-positive range are left
  /// unpenalized.
  static JointLimitCost from_limits(const ChainModel<S, N>& model, const S& fraction,
                                    const S& weight = S(1)) {
    JointLimitCost c;
    c.weight = weight;
    for (int i = 0; i < N; ++i) {
      const S lo = model.lower(i), hi = model.upper(i);
      if (!(lo < hi)) continue;
      const S centre = (lo + hi) / S(2), half = (hi - lo) / S(2);
      c.lower_threshold(i) = centre - fraction * half;
      c.upper_threshold(i) = centre + fraction * half;
      const S span = (S(1) - fraction) * half;
      c.inv_lower_span2(i) = S(1) / (span * span);
      c.inv_upper_span2(i) = c.inv_lower_span2(i);
    }
    return c;
  }

  /// Value of Eq. (37) and gradient Eq. (43), both times `weight`.
  S add(const JointVector& q, JointVector& grad) const {
    S value = S(0);
    for (int i = 0; i < N; ++i) {
      const S qi = q(i);
      if (upper_threshold(i) < qi) {
        const S d = qi - upper_threshold(i);
        value += d * d * inv_upper_span2(i);
        grad(i) += weight * S(2) * d * inv_upper_span2(i);
      } else if (qi < lower_threshold(i)) {
        const S d = qi - lower_threshold(i);
        value += d * d * inv_lower_span2(i);
        grad(i) += weight * S(2) * d * inv_lower_span2(i);
      }
    }
    return weight * value;
  }
  S add(const ChainModel<S, N>&, const ChainData<S, N>&, const JointVector& q,
        JointVector& grad) const {
    return add(q, grad);
  }
};

/// Sum of two configuration costs (nest for more: CostSum<A, CostSum<B, C>>).
template <class A, class B>
struct CostSum {
  A first;
  B second;
  template <class S, int N>
  S add(const ChainModel<S, N>& model, const ChainData<S, N>& fk,
        const Eigen::Matrix<S, N, 1>& q, Eigen::Matrix<S, N, 1>& grad) const {
    return first.add(model, fk, q, grad) + second.add(model, fk, q, grad);
  }
};

template <class A, class B>
CostSum<A, B> make_cost_sum(const A& a, const B& b) {
  return CostSum<A, B>{a, b};
}

}  // namespace predik
