// SPDX-License-Identifier: Apache-2.0
// predik/safety.hpp — a hard safety filter on the joint-velocity command:
// whatever produced the reference q̇_ref (MPC, local IK, a teach pendant),
// the command that leaves the filter keeps every collision pair above the
// safety distance d_s (linearized over one control period Δt, see the
// guarantee below) and never violates a joint position or speed limit. The
// task gives way when it has to, and the result says so
// (Status::task_relaxed, with the achieved task error).
//
// Formulation (one control period Δt, configuration q, reference q̇_ref):
//
//   min_q̇  ½ ‖q̇ − q̇_ref‖²_W                                            (1)
//   s.t.   J q̇ = v,   v = J q̇_ref  (the task motion of the reference)     (2)
//          ∂d_k/∂q q̇ ≥ −κ_c (d_k − d_s)  for every pair with d_k < d_i   (3)
//          lo_i ≤ q̇_i ≤ hi_i                                              (4)
//
//   (3) is the velocity damper of Faverjon & Tournassoud (1987) as used by
//       Kanehiro et al. (2008): ḋ ≥ −ξ (d − d_s)/(d_i − d_s), i.e.
//       κ_c = ξ/(d_i − d_s), with ∂d/∂q = nᵀ(J_p(p_b) − J_p(p_a)) from
//       self_collision.hpp. Deviation: κ_c is capped at 1/Δt, so that the
//       discrete step cannot overshoot (see the guarantee). Below d_s the
//       same line demands separation (a repulsion of κ_c (d_s − d)).
//   (4) lo_i = max(−v_max,i, κ_q (lower_i − q_i)),
//       hi_i = min(+v_max,i, κ_q (upper_i − q_i)): the speed limit and the
//       position limit q + Δt q̇ ∈ [lower, upper] with a damper of gain
//       κ_q ≤ 1/Δt near the limit (q_i + Δt hi_i = upper_i − (1 − κ_q Δt)
//       (upper_i − q_i) ≤ upper_i). Outside a limit the same line demands
//       motion back; if that needs more than the speed limit, the speed
//       limit wins (hi = lo = −v_max).
//
// When (2)–(4) cannot hold together, the constraints win (lexicographic
// order, regularized): the task is tracked in least squares inside them,
//
//   min_q̇  ½ ‖J q̇ − v‖² + ½ ε ‖q̇ − q̇_ref‖²_W   s.t. (3), (4),           (5)
//
// with ε = sqrt(eps_S) · ‖J W^-1/2‖²_F / N (a tie-break among the motions
// that achieve the same task error; its effect on the task error is
// O(ε)), and the result carries Status::task_relaxed and |J q̇ − v|. If
// even (3)–(4) are infeasible (a repulsion or a recovery that the speed
// limits cannot deliver together), their right-hand sides are relaxed to
// "do not approach" (b ← min(b, 0), which q̇ = 0 always satisfies) and
// `recovery_relaxed` is set.
//
// Solver: the dual active-set method of Goldfarb & Idnani (1983, "A
// numerically stable dual method for solving strictly convex quadratic
// programs", Math. Programming 27) in the coordinates y where the Hessian
// is the identity (y = W^1/2 q̇ for (1); y = Lᵀq̇, H = LLᵀ for (5)). The
// working set is kept as an orthonormal basis Q and an upper-triangular R
// with N_A = Q R (modified Gram–Schmidt, re-orthogonalized once when the
// first pass cancels more than half of the row's norm: the criterion of
// Daniel, Gragg, Kaufman & Stewart 1976 with η = 1/√2; after a drop, Q and R
// are rebuilt from the remaining rows). It starts at
// the unconstrained optimum q̇_ref, adds the task rows (2), then the most
// violated inequality (preferring the previous cycle's active set: warm
// start) until none is violated. At most K inequalities are in the working
// set and at most `max_iterations` add/drop steps are taken; hitting either
// bound returns Status::deadline with a feasible point (see below).
//
// Verification (SafetyOptions::verify_next_step, on by default): the true
// distances at q + Δt q̇ are evaluated (one more FK and broad-phase distance
// pass). Every pair below d_s there gets its damper row tightened, or added
// when it was outside d_i at q, so that its linearized prediction exceeds
// d_s by 1.25 times the observed gap between prediction and truth (the
// second-order term of the motion). A pair that is already below d_s at q
// is held to the damper's own promise instead, the recovery
// d + Δt κ_c (d_s − d), and accepted as long as it does not approach (a
// pair that no joint moves stays acceptable). Then the QP is solved again, for at most
// `max_corrections` rounds. If the rounds run out, the filter holds
// (q̇ = 0, Status::deadline).
//
// Passthrough: when q̇_ref satisfies (3) and (4) exactly (and, with
// verification, every true distance at q + Δt q̇_ref is ≥ d_s), it is
// returned bit-identically (status ok, active = false). The cycle then
// costs the distance check plus one gradient per pair inside d_i. A pair
// whose bounding spheres are farther apart than d_i costs only that test.
//
// Deadline fallback: the last iterate and q̇_ref are each scaled towards
// q̇ = 0 until every constraint holds in its "do not approach" form
// (b ← min(b, 0)), and the one with the smaller task error is returned.
// q̇ = 0 satisfies all of them, so the fallback is always feasible.
//
// Guarantee (docs/safety.md §4): for the capsule model and an ideal
// execution q_next = q + Δt q̇, every pair with d ≥ d_s at q has d ≥ d_s at
// q_next (verified; without verification only the linearized
//   d_k + Δt ∂d_k/∂q q̇ ≥ d_s + (1 − κ_c Δt)(d_k − d_s) ≥ d_s
// holds, to a few ulps), and the joint positions and speeds stay exactly
// inside their limits. Between the samples the motion is linear in q, and
// its deviation is second order. Three things are outside the filter: the
// capsule model's accuracy, the drives' tracking of the command, and
// acceleration limits.
//
// Everything is fixed-size: no heap, no exceptions, no RTTI; math through
// ADL, constants through cst<S>().
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>

#include <Eigen/Core>

#include "predik/chain.hpp"
#include "predik/config.hpp"
#include "predik/pseudoinverse.hpp"
#include "predik/self_collision.hpp"
#include "predik/task.hpp"

namespace predik {

// ---------------------------------------------------------------------------
// Options.

/// Parameters of the safety filter (SI units).
template <class S, int N>
struct SafetyOptions {
  using JointVector = Eigen::Matrix<S, N, 1>;  ///< one value per joint
  /// d_s [m]: no pair may come closer (linearized over one period).
  S safety_distance = cst<S>(0.01);
  /// d_i [m]: pairs closer than this get a damper constraint (3).
  S influence_distance = cst<S>(0.05);
  /// ξ [m/s]: approach speed the damper allows at d = d_i (Kanehiro et
  /// al. 2008); κ_c = ξ/(d_i − d_s), used as min(κ_c, 1/Δt).
  S damper_speed = cst<S>(0.4);
  /// κ_q [1/s]: gain of the joint-position damper, used as min(κ_q, 1/Δt).
  S joint_damper_gain = cst<S>(10);
  /// Enforce q + Δt q̇ ∈ [lower, upper] (with the damper).
  bool joint_position_limits = true;
  /// Enforce |q̇_i| ≤ max_velocity_i.
  bool joint_speed_limits = true;
  /// diag(W⁻¹) of the weighted change ‖q̇ − q̇_ref‖²_W (entries > 0).
  JointVector w_inv = JointVector::Ones();
  /// Bound on the add/drop steps of the active-set solver per QP.
  int max_iterations = 40;
  /// Check the true distances at q + Δt q̇ (one more FK and distance
  /// evaluation per cycle) and tighten the dampers of pairs that the
  /// linearization lets below d_s (also pairs that were outside d_i).
  bool verify_next_step = true;
  /// Tightening rounds per call; when exhausted the filter holds (q̇ = 0,
  /// Status::deadline).
  int max_corrections = 3;

  /// ok; not_finite_input for a NaN/Inf parameter; bad_argument for
  /// d_i ≤ d_s, ξ ≤ 0, κ_q ≤ 0, a non-positive weight or max_iterations < 1.
  [[nodiscard]] Status validate() const {
    if (!is_finite(safety_distance) || !is_finite(influence_distance) || !is_finite(damper_speed) ||
        !is_finite(joint_damper_gain) || !all_finite(w_inv))
      return Status::not_finite_input;
    if (!(safety_distance < influence_distance) || !(S(0) < damper_speed) || !(S(0) < joint_damper_gain) ||
        max_iterations < 1 || max_corrections < 0)
      return Status::bad_argument;
    for (int i = 0; i < N; ++i)
      if (!(S(0) < w_inv.coeff(i))) return Status::bad_argument;
    return Status::ok;
  }
};

// ---------------------------------------------------------------------------
// The QP of one cycle (usable on its own, e.g. with constraints of your own).

/// The inequality constraints of one cycle in joint-velocity space:
/// general rows  row[k]ᵀ q̇ ≥ bound[k]  (k < count ≤ NC) and the box
/// lower ≤ q̇ ≤ upper. Constraint numbering in results: row k is k, the
/// upper bound of joint i is NC + 2i, its lower bound NC + 2i + 1.
template <class S, int N, int NC>
struct SafetyConstraints {
  static_assert(NC >= 0, "the row capacity must not be negative");
  using JointVector = Eigen::Matrix<S, N, 1>;                   ///< one value per joint
  std::array<JointVector, static_cast<std::size_t>(NC)> row{};  ///< a_k
  std::array<S, static_cast<std::size_t>(NC)> bound{};          ///< b_k
  /// Caller's tag of row k (the filter stores the pair index; warm start).
  std::array<std::int16_t, static_cast<std::size_t>(NC)> tag{};
  int count = 0;                                                              ///< rows in use
  JointVector lower = JointVector::Constant(Eigen::NumTraits<S>::lowest());   ///< box lower bound
  JointVector upper = JointVector::Constant(Eigen::NumTraits<S>::highest());  ///< box upper bound

  /// Appends a row; false (and nothing appended) when all NC rows are used.
  bool add(const JointVector& a, const S& b, std::int16_t row_tag) {
    if (count >= NC) return false;
    const auto u = static_cast<std::size_t>(count);
    row[u] = a;
    bound[u] = b;
    tag[u] = row_tag;
    ++count;
    return true;
  }
};

/// Outcome of solve_safety_qp.
template <class S, int N, int K>
struct [[nodiscard]] SafetyQpResult {
  using JointVector = Eigen::Matrix<S, N, 1>;  ///< one value per joint
  JointVector qdot = JointVector::Zero();      ///< the solution (or the deadline fallback)
  /// ok (task kept as an equality); task_relaxed (least-squares task (5));
  /// deadline (iteration or capacity bound: feasible fallback); not_finite_input.
  Status status = Status::not_initialized;
  int iterations = 0;  ///< add/drop steps taken
  int active = 0;      ///< inequality constraints in the final working set
  /// Their numbers (SafetyConstraints numbering), active entries first.
  std::array<int, static_cast<std::size_t>(K)> active_constraints{};
  S task_error = S(0);            ///< |J q̇ − v|
  bool recovery_relaxed = false;  ///< the bounds were relaxed to "do not approach"
};

/// Scratch of solve_safety_qp, sized at compile time: N joints, M task
/// rows, NC general rows, at most K inequalities in the working set.
template <class S, int N, int M, int NC, int K>
struct SafetyQpWorkspace {
  static_assert(N >= 1 && M >= 1 && M <= N, "1 <= M <= N");
  static_assert(K >= 1, "the working set must hold at least one inequality");
  /// Capacity of the working set: linearly independent rows in R^N.
  static constexpr int max_active = N < M + K ? N : M + K;
  /// Number of constraints (general rows and box sides).
  static constexpr int num_constraints = NC + 2 * N;
  using JointVector = Eigen::Matrix<S, N, 1>;  ///< one value per joint

  Eigen::Matrix<S, N, max_active> Q;           ///< orthonormal basis of the working set (y space)
  Eigen::Matrix<S, max_active, max_active> R;  ///< N_A = Q R, upper triangular
  std::array<int, static_cast<std::size_t>(max_active)> id{};  ///< entry → constraint (−1 − j: task row j)
  /// Multipliers of the inequality entries (those of the task rows are
  /// never needed: equalities are not dropped, and are not kept up to date).
  std::array<S, static_cast<std::size_t>(max_active)> u{};
  std::array<bool, static_cast<std::size_t>(num_constraints)> in_set{};  ///< constraint in the working set
  std::array<S, static_cast<std::size_t>(num_constraints)> inv_norm{};   ///< 1/|a| (0: row ignored)
  int size = 0;                                                          ///< entries in the working set
  int inequalities = 0;                                                  ///< of which inequalities
  Eigen::Matrix<S, N, N> L;                                              ///< Cholesky factor of H of (5)
  JointVector scale;           ///< sqrt(w_inv): y = q̇ ⊘ scale in (1)
  JointVector y;               ///< current iterate in y space
  bool least_squares = false;  ///< phase (5) instead of (1)–(2)
  bool relaxed = false;        ///< bounds relaxed to "do not approach"
};

namespace detail {

/// Outcome of one Goldfarb–Idnani run.
enum class GiOutcome : std::uint8_t { optimal, infeasible, limit };

/// Relative tolerance on the linear dependence of a new row: |z|² ≤ τ²|n|².
template <class S>
S gi_dependence_tol2() {
  return cst<S>(256) * Eigen::NumTraits<S>::epsilon();
}

/// Bounds of the constraints as the QP uses them: as set, or in their
/// relaxed "do not approach" form (b ← min(b, 0), the box widened to
/// contain 0), which q̇ = 0 always satisfies.
template <class S, int N, int NC>
S row_bound(const SafetyConstraints<S, N, NC>& cons, std::size_t u, bool relaxed) {
  return relaxed ? min_of(cons.bound[u], S(0)) : cons.bound[u];
}
/// Upper box bound of joint i (see row_bound).
template <class S, int N, int NC>
S upper_bound_of(const SafetyConstraints<S, N, NC>& cons, int i, bool relaxed) {
  return relaxed ? max_of(cons.upper(i), S(0)) : cons.upper(i);
}
/// Lower box bound of joint i (see row_bound).
template <class S, int N, int NC>
S lower_bound_of(const SafetyConstraints<S, N, NC>& cons, int i, bool relaxed) {
  return relaxed ? min_of(cons.lower(i), S(0)) : cons.lower(i);
}

// The vector operations of the solver's inner loops are written out as
// loops over N (and not as Eigen expressions): with the firmware's tight
// inlining budgets, GCC otherwise calls Eigen's per-coefficient assignment
// kernel once per entry.

/// aᵀb of two R-vectors.
template <class S, int R>
S dot_of(const Eigen::Matrix<S, R, 1>& a, const Eigen::Matrix<S, R, 1>& b) {
  S s = S(0);
  for (int i = 0; i < R; ++i) s += a(i) * b(i);
  return s;
}

/// y += t z for R-vectors.
template <class S, int R>
void add_scaled(Eigen::Matrix<S, R, 1>& y, const S& t, const Eigen::Matrix<S, R, 1>& z) {
  for (int i = 0; i < R; ++i) y(i) += t * z(i);
}

/// Constraint c in x space: a q̇ ≥ b (task rows c < 0 are equalities).
template <class S, int N, int M, int NC, int K, class DerivedJ, class DerivedV>
void safety_row(const SafetyQpWorkspace<S, N, M, NC, K>& ws, const SafetyConstraints<S, N, NC>& cons,
                const Eigen::MatrixBase<DerivedJ>& J, const Eigen::MatrixBase<DerivedV>& v, int c,
                Eigen::Matrix<S, N, 1>& a, S& b) {
  if (c < 0) {
    const int j = -1 - c;
    for (int i = 0; i < N; ++i) a(i) = J.coeff(j, i);
    b = v.coeff(j);
    return;
  }
  if (c < NC) {
    const auto u = static_cast<std::size_t>(c);
    for (int i = 0; i < N; ++i) a(i) = cons.row[u](i);
    b = row_bound(cons, u, ws.relaxed);
    return;
  }
  const int i = (c - NC) / 2;
  for (int k = 0; k < N; ++k) a(k) = S(0);
  if ((c - NC) % 2 == 0) {  // upper: −q̇_i ≥ −upper_i
    a(i) = S(-1);
    b = -upper_bound_of(cons, i, ws.relaxed);
  } else {  // lower: q̇_i ≥ lower_i
    a(i) = S(1);
    b = lower_bound_of(cons, i, ws.relaxed);
  }
}

/// n = row a in y space: a ⊙ scale (phase 1), L⁻¹ a (phase (5)).
template <class S, int N, int M, int NC, int K>
Eigen::Matrix<S, N, 1> to_y_row(const SafetyQpWorkspace<S, N, M, NC, K>& ws,
                                const Eigen::Matrix<S, N, 1>& a) {
  Eigen::Matrix<S, N, 1> n;
  if (!ws.least_squares) {
    for (int i = 0; i < N; ++i) n(i) = a(i) * ws.scale(i);
    return n;
  }
  for (int i = 0; i < N; ++i) n(i) = a(i);
  forward_substitute(ws.L, n);
  return n;
}

/// q̇ of the iterate y: y ⊙ scale (phase 1), L⁻ᵀ y (phase (5)).
template <class S, int N, int M, int NC, int K>
Eigen::Matrix<S, N, 1> to_x(const SafetyQpWorkspace<S, N, M, NC, K>& ws, const Eigen::Matrix<S, N, 1>& y) {
  Eigen::Matrix<S, N, 1> x;
  if (!ws.least_squares) {
    for (int i = 0; i < N; ++i) x(i) = y(i) * ws.scale(i);
    return x;
  }
  for (int i = 0; i < N; ++i) x(i) = y(i);
  back_substitute_transposed(ws.L, x);
  return x;
}

/// z = n − Q Qᵀ n over the working set, w = Qᵀ n (the coordinates of the
/// projection: N_A R⁻¹ w = Q w); nn = |n|². One modified Gram–Schmidt pass,
/// and a second one only when the first left |z|² ≤ ½|n|² (DGKS criterion,
/// η = 1/√2: without such cancellation one pass is orthogonal to working
/// precision). Returns |z|².
template <class S, int N, int M, int NC, int K>
S gi_orthogonalize(const SafetyQpWorkspace<S, N, M, NC, K>& ws, const Eigen::Matrix<S, N, 1>& n, const S& nn,
                   Eigen::Matrix<S, N, 1>& z,
                   Eigen::Matrix<S, SafetyQpWorkspace<S, N, M, NC, K>::max_active, 1>& w) {
  // On a local copy of z (which the compiler may keep in registers: z and
  // ws.Q could alias as far as it knows).
  std::array<S, static_cast<std::size_t>(N)> zl;
  for (int i = 0; i < N; ++i) zl[static_cast<std::size_t>(i)] = n(i);
  S zz = nn;
  for (int pass = 0; pass < 2 && ws.size > 0; ++pass) {
    for (int j = 0; j < ws.size; ++j) {
      const S* q = &ws.Q.coeffRef(0, j);
      S c = S(0);
      for (int i = 0; i < N; ++i) c += q[i] * zl[static_cast<std::size_t>(i)];
      for (int i = 0; i < N; ++i) zl[static_cast<std::size_t>(i)] -= c * q[i];
      w(j) = pass == 0 ? c : S(w(j) + c);
    }
    zz = S(0);
    for (int i = 0; i < N; ++i) zz += zl[static_cast<std::size_t>(i)] * zl[static_cast<std::size_t>(i)];
    if (nn < zz + zz) break;  // |z|² > ½|n|²
  }
  for (int i = 0; i < N; ++i) z(i) = zl[static_cast<std::size_t>(i)];
  return zz;
}

/// r = R⁻¹ w over the working-set entries e ≥ first (back substitution: the
/// entries below `first` do not enter these; with first = the number of
/// task rows, which lead the working set, r of every inequality entry).
template <class S, int N, int M, int NC, int K>
void gi_back_solve(const SafetyQpWorkspace<S, N, M, NC, K>& ws,
                   const Eigen::Matrix<S, SafetyQpWorkspace<S, N, M, NC, K>::max_active, 1>& w,
                   Eigen::Matrix<S, SafetyQpWorkspace<S, N, M, NC, K>::max_active, 1>& r, int first) {
  for (int i = ws.size - 1; i >= first; --i) {
    S s = w(i);
    for (int k = i + 1; k < ws.size; ++k) s -= ws.R(i, k) * r(k);
    r(i) = s / ws.R(i, i);
  }
}

/// Appends the orthogonalized row (z, w) as constraint c with multiplier u.
template <class S, int N, int M, int NC, int K>
void gi_append(SafetyQpWorkspace<S, N, M, NC, K>& ws, const Eigen::Matrix<S, N, 1>& z,
               const Eigen::Matrix<S, SafetyQpWorkspace<S, N, M, NC, K>::max_active, 1>& w, const S& znorm,
               int c, const S& u) {
  const int e = ws.size;
  for (int i = 0; i < N; ++i) ws.Q(i, e) = z(i) / znorm;
  for (int k = 0; k < e; ++k) ws.R(k, e) = w(k);
  ws.R(e, e) = znorm;  // (below the diagonal R is never read)
  ws.id[static_cast<std::size_t>(e)] = c;
  ws.u[static_cast<std::size_t>(e)] = u;
  if (c >= 0) {
    ws.in_set[static_cast<std::size_t>(c)] = true;
    ++ws.inequalities;
  }
  ++ws.size;
}

/// Removes working-set entry k and rebuilds Q, R from the remaining rows.
template <class S, int N, int M, int NC, int K, class DerivedJ, class DerivedV>
void gi_drop(SafetyQpWorkspace<S, N, M, NC, K>& ws, const SafetyConstraints<S, N, NC>& cons,
             const Eigen::MatrixBase<DerivedJ>& J, const Eigen::MatrixBase<DerivedV>& v, int k) {
  using std::sqrt;
  constexpr int QM = SafetyQpWorkspace<S, N, M, NC, K>::max_active;
  const int c = ws.id[static_cast<std::size_t>(k)];
  if (c >= 0) {
    ws.in_set[static_cast<std::size_t>(c)] = false;
    --ws.inequalities;
  }
  std::array<int, static_cast<std::size_t>(QM)> ids = ws.id;
  std::array<S, static_cast<std::size_t>(QM)> us = ws.u;
  const int old = ws.size;
  ws.size = 0;
  ws.inequalities = 0;
  Eigen::Matrix<S, N, 1> a, n, z;
  Eigen::Matrix<S, QM, 1> w;
  S b;
  for (int e = 0; e < old; ++e) {
    if (e == k) continue;
    const int ce = ids[static_cast<std::size_t>(e)];
    if (ce >= 0) ws.in_set[static_cast<std::size_t>(ce)] = false;
    safety_row(ws, cons, J, v, ce, a, b);
    n = to_y_row(ws, a);
    const S nn = dot_of(n, n);
    const S zz = gi_orthogonalize(ws, n, nn, z, w);
    if (!(gi_dependence_tol2<S>() * nn < zz)) continue;  // became dependent: leave it out
    gi_append(ws, z, w, S(sqrt(zz)), ce, us[static_cast<std::size_t>(e)]);
  }
}

/// Slack a q̇ − b of constraint c ≥ 0 at x and its feasibility tolerance;
/// box sides without forming their rows.
template <class S, int N, int M, int NC, int K>
void gi_slack(const SafetyQpWorkspace<S, N, M, NC, K>& ws, const SafetyConstraints<S, N, NC>& cons,
              const Eigen::Matrix<S, N, 1>& x, int c, S& slack, S& tol) {
  using std::abs;
  const S tol_rel = cst<S>(64) * Eigen::NumTraits<S>::epsilon();
  if (c < NC) {
    const auto u = static_cast<std::size_t>(c);
    const S b = row_bound(cons, u, ws.relaxed);
    S ax = S(0), mag = abs(b) + S(1);
    for (int i = 0; i < N; ++i) {
      const S t = cons.row[u](i) * x(i);
      ax += t;
      mag += abs(t);
    }
    slack = ax - b;
    tol = tol_rel * mag;
    return;
  }
  const int i = (c - NC) / 2;
  if ((c - NC) % 2 == 0) {
    const S hi = upper_bound_of(cons, i, ws.relaxed);
    slack = hi - x(i);
    tol = tol_rel * (abs(hi) + abs(x(i)) + S(1));
  } else {
    const S lo = lower_bound_of(cons, i, ws.relaxed);
    slack = x(i) - lo;
    tol = tol_rel * (abs(lo) + abs(x(i)) + S(1));
  }
}

/// The most violated inequality at x (scaled by 1/|a|), preferring the
/// constraints listed in `prefer` (warm start); −1 when none is violated.
template <class S, int N, int M, int NC, int K>
int gi_pick(const SafetyQpWorkspace<S, N, M, NC, K>& ws, const SafetyConstraints<S, N, NC>& cons,
            const Eigen::Matrix<S, N, 1>& x, const int* prefer, int num_prefer) {
  auto violation = [&](int c, S& scaled) {
    const auto uc = static_cast<std::size_t>(c);
    if (ws.in_set[uc] || ws.inv_norm[uc] == S(0)) return false;
    S slack, tol;
    gi_slack(ws, cons, x, c, slack, tol);
    if (!(slack < -tol)) return false;
    scaled = slack * ws.inv_norm[uc];
    return true;
  };
  S scaled = S(0);
  for (int p = 0; p < num_prefer; ++p) {
    const int c = prefer[p];
    if (c >= 0 && c < SafetyQpWorkspace<S, N, M, NC, K>::num_constraints && (c >= NC || c < cons.count) &&
        violation(c, scaled))
      return c;
  }
  int best = -1;
  S best_scaled = S(0);
  for (int c = 0; c < SafetyQpWorkspace<S, N, M, NC, K>::num_constraints; ++c) {
    if (c < NC && c >= cons.count) {
      c = NC - 1;  // skip the unused rows
      continue;
    }
    if (violation(c, scaled) && (best < 0 || scaled < best_scaled)) {
      best = c;
      best_scaled = scaled;
    }
  }
  return best;
}

/// Goldfarb–Idnani on min ½|y − y0|² (ws.y holds y0 on entry and the
/// iterate on return) with the task rows as equalities when `with_task`.
template <class S, int N, int M, int NC, int K, class DerivedJ, class DerivedV>
GiOutcome gi_solve(SafetyQpWorkspace<S, N, M, NC, K>& ws, const SafetyConstraints<S, N, NC>& cons,
                   const Eigen::MatrixBase<DerivedJ>& J, const Eigen::MatrixBase<DerivedV>& v, bool with_task,
                   const int* prefer, int num_prefer, int max_iterations, int& iterations) {
  using std::sqrt;
  using W = SafetyQpWorkspace<S, N, M, NC, K>;
  constexpr int QM = W::max_active;
  ws.size = 0;
  ws.inequalities = 0;
  ws.in_set.fill(false);
  Eigen::Matrix<S, N, 1> a, n, z;
  Eigen::Matrix<S, QM, 1> w, r;
  S b;
  const S tol2 = gi_dependence_tol2<S>();
  // Equalities: full steps onto each task row (dependent rows are implied
  // by the others when v = J q̇_ref and are left out). Their multipliers
  // are not needed (see SafetyQpWorkspace::u).
  if (with_task) {
    // Task rows are equalities of phase (1)–(2) only (the least-squares
    // phase (5) runs without them), so their y-space row is J_j ⊙ scale:
    // safety_row + to_y_row of row j without the copy through a.
    eigen_assert(!ws.least_squares && "task rows enter the working set in phase (1)-(2) only");
    for (int j = 0; j < M && ws.size < QM; ++j) {
      for (int i = 0; i < N; ++i) n(i) = J.coeff(j, i) * ws.scale(i);
      b = v.coeff(j);
      const S nn = dot_of(n, n);
      const S zz = gi_orthogonalize(ws, n, nn, z, w);
      if (!(tol2 * nn < zz)) continue;
      const S t = -(dot_of(n, ws.y) - b) / zz;
      add_scaled(ws.y, t, z);
      gi_append(ws, z, w, S(sqrt(zz)), -1 - j, t);
    }
  }
  for (;;) {
    const Eigen::Matrix<S, N, 1> x = to_x(ws, ws.y);
    const int p = gi_pick(ws, cons, x, prefer, num_prefer);
    if (p < 0) return GiOutcome::optimal;
    if (iterations >= max_iterations) return GiOutcome::limit;
    safety_row(ws, cons, J, v, p, a, b);
    n = to_y_row(ws, a);
    const S nn = dot_of(n, n);
    S u_p = S(0);
    for (;;) {
      ++iterations;
      const S zz = gi_orthogonalize(ws, n, nn, z, w);
      const int first = ws.size - ws.inequalities;  // the task rows lead the working set
      gi_back_solve(ws, w, r, first);
      const S slack = dot_of(n, ws.y) - b;
      // Dual step length: the first inequality multiplier to reach 0.
      int k = -1;
      S t1 = S(0);
      for (int e = first; e < ws.size; ++e) {
        if (!(S(0) < r(e))) continue;
        const S te = ws.u[static_cast<std::size_t>(e)] / r(e);
        if (k < 0 || te < t1) {
          k = e;
          t1 = te;
        }
      }
      const bool primal = tol2 * nn < zz;
      if (!primal && k < 0) return GiOutcome::infeasible;
      const S t2 = primal ? S(-slack / zz) : S(0);
      const bool full = primal && (k < 0 || !(t1 < t2));
      const S t = full ? t2 : t1;
      if (primal) add_scaled(ws.y, t, z);
      for (int e = first; e < ws.size; ++e) ws.u[static_cast<std::size_t>(e)] -= t * r(e);
      u_p += t;
      if (full) {
        if (ws.inequalities >= K || ws.size >= QM) return GiOutcome::limit;
        gi_append(ws, z, w, S(sqrt(zz)), p, u_p);
        break;
      }
      gi_drop(ws, cons, J, v, k);
      if (iterations >= max_iterations) return GiOutcome::limit;
    }
  }
}

/// Largest t ∈ [0, 1] with t·x satisfying every constraint in its "do not
/// approach" form (b ← min(b, 0), which x = 0 satisfies); returns t·x.
template <class S, int N, int NC>
Eigen::Matrix<S, N, 1> scale_to_feasible(const SafetyConstraints<S, N, NC>& cons,
                                         const Eigen::Matrix<S, N, 1>& x) {
  S t = S(1);
  for (int k = 0; k < cons.count; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const S b = row_bound(cons, u, true);
    const S ax = cons.row[u].dot(x);
    if (ax < b) t = min_of(t, S(b / ax));  // both negative
  }
  for (int i = 0; i < N; ++i) {
    const S hi = upper_bound_of(cons, i, true);
    const S lo = lower_bound_of(cons, i, true);
    if (hi < x(i)) t = min_of(t, S(hi / x(i)));
    if (x(i) < lo) t = min_of(t, S(lo / x(i)));
  }
  t = max_of(S(0), t);
  Eigen::Matrix<S, N, 1> y = t * x;
  // The products above round: enforce the box exactly, and fall back to 0
  // if a general row still fails by rounding.
  for (int i = 0; i < N; ++i)
    y(i) = clamp(y(i), lower_bound_of(cons, i, true), upper_bound_of(cons, i, true));
  for (int k = 0; k < cons.count; ++k) {
    const auto u = static_cast<std::size_t>(k);
    if (cons.row[u].dot(y) < row_bound(cons, u, true)) return Eigen::Matrix<S, N, 1>::Zero();
  }
  return y;
}

/// Task residual |J x − v|.
template <class S, int N, class DerivedJ, class DerivedV>
S task_residual(const Eigen::MatrixBase<DerivedJ>& J, const Eigen::MatrixBase<DerivedV>& v,
                const Eigen::Matrix<S, N, 1>& x) {
  using std::sqrt;
  S s = S(0);
  for (int j = 0; j < DerivedJ::RowsAtCompileTime; ++j) {
    S r = -v.coeff(j);
    for (int i = 0; i < N; ++i) r += J.coeff(j, i) * x(i);
    s += r * r;
  }
  return sqrt(s);
}

/// Sets up phase (5): H = JᵀJ + ε W = L Lᵀ, y0 = L⁻¹ (Jᵀ v + ε W q̇_ref).
/// False when H is not positive definite (NaN).
template <class S, int N, int M, int NC, int K, class DerivedJ, class DerivedV>
bool setup_least_squares(SafetyQpWorkspace<S, N, M, NC, K>& ws, const Eigen::MatrixBase<DerivedJ>& J,
                         const Eigen::MatrixBase<DerivedV>& v, const Eigen::Matrix<S, N, 1>& x_ref,
                         const Eigen::Matrix<S, N, 1>& w_inv) {
  using std::sqrt;
  Eigen::Matrix<S, N, N> H;  // JᵀJ (lower triangle), then + ε W
  for (int c = 0; c < N; ++c)
    for (int rr = c; rr < N; ++rr) {
      S s = S(0);
      for (int j = 0; j < M; ++j) s += J.coeff(j, rr) * J.coeff(j, c);
      H(rr, c) = s;
    }
  S fro = S(0);  // |J W^-1/2|_F² = Σ_i (JᵀJ)_ii w_inv,i
  for (int i = 0; i < N; ++i) fro += H(i, i) * w_inv(i);
  const S root_eps = sqrt(Eigen::NumTraits<S>::epsilon());
  const S eps = root_eps * max_of(S(fro / static_cast<S>(N)), S(1));
  for (int i = 0; i < N; ++i) H(i, i) += eps / w_inv(i);
  if (!(S(0) < cholesky_lower(H, ws.L))) return false;
  Eigen::Matrix<S, N, 1> c;
  for (int i = 0; i < N; ++i) {
    S s = eps * x_ref(i) / w_inv(i);
    for (int j = 0; j < M; ++j) s += J.coeff(j, i) * v.coeff(j);
    c(i) = s;
  }
  ws.least_squares = true;
  ws.y = to_y_row(ws, c);
  return true;
}

}  // namespace detail

/// Solves the QP of one cycle, (1)–(4), falling back to (5) when the task
/// cannot hold inside the constraints (see the top of this file).
/// `prefer` lists constraints to try first (the previous active set).
///
/// Returns (in the result): ok; task_relaxed; deadline (iteration/capacity
/// bound: the feasible fallback); not_finite_input for NaN/Inf in J, v,
/// q̇_ref or a constraint (q̇ = 0 then); bad_argument for max_iterations < 1
/// or a non-positive weight.
template <class S, int N, int M, int NC, int K, class DerivedJ, class DerivedV>
SafetyQpResult<S, N, K> solve_safety_qp(SafetyQpWorkspace<S, N, M, NC, K>& ws,
                                        const SafetyConstraints<S, N, NC>& cons,
                                        const Eigen::MatrixBase<DerivedJ>& J,
                                        const Eigen::MatrixBase<DerivedV>& v,
                                        const Eigen::Matrix<S, N, 1>& qdot_ref,
                                        const Eigen::Matrix<S, N, 1>& w_inv, int max_iterations,
                                        const int* prefer = nullptr, int num_prefer = 0) {
  static_assert(DerivedJ::RowsAtCompileTime == M && DerivedJ::ColsAtCompileTime == N, "J must be M×N");
  static_assert(DerivedV::RowsAtCompileTime == M && DerivedV::ColsAtCompileTime == 1,
                "v must be an M-vector");
  using std::sqrt;
  using Result = SafetyQpResult<S, N, K>;
  Result res;
  if (max_iterations < 1) {
    res.status = Status::bad_argument;
    return res;
  }
  if (!all_finite(J) || !all_finite(v) || !all_finite(qdot_ref) || !all_finite(w_inv) ||
      !all_finite(cons.lower) || !all_finite(cons.upper)) {
    res.status = Status::not_finite_input;
    return res;
  }
  for (int i = 0; i < N; ++i)
    if (!(S(0) < w_inv(i))) {
      res.status = Status::bad_argument;
      return res;
    }
  for (int k = 0; k < cons.count; ++k) {
    const auto u = static_cast<std::size_t>(k);
    if (!all_finite(cons.row[u]) || !is_finite(cons.bound[u])) {
      res.status = Status::not_finite_input;
      return res;
    }
  }
  // Row scales for the choice of the most violated constraint; a row with
  // |a| ≈ 0 cannot be influenced and is ignored (its bound ≤ 0 holds anyway).
  const S tiny = Eigen::NumTraits<S>::epsilon();
  ws.inv_norm.fill(S(0));
  for (int k = 0; k < cons.count; ++k) {
    const S nn = cons.row[static_cast<std::size_t>(k)].squaredNorm();
    if (tiny < nn) ws.inv_norm[static_cast<std::size_t>(k)] = S(1) / sqrt(nn);
  }
  for (int c = NC; c < SafetyQpWorkspace<S, N, M, NC, K>::num_constraints; ++c)
    ws.inv_norm[static_cast<std::size_t>(c)] = S(1);

  int iterations = 0;
  auto finish = [&](Status status) {
    Eigen::Matrix<S, N, 1> x = detail::to_x(ws, ws.y);
    // The box is exact: remove the last ulps of an active bound.
    for (int i = 0; i < N; ++i) {
      x(i) = clamp(x(i), detail::lower_bound_of(cons, i, ws.relaxed),
                   detail::upper_bound_of(cons, i, ws.relaxed));
    }
    res.qdot = x;
    res.status = status;
    res.active = 0;
    for (int e = 0; e < ws.size && res.active < K; ++e)
      if (ws.id[static_cast<std::size_t>(e)] >= 0)
        res.active_constraints[static_cast<std::size_t>(res.active++)] = ws.id[static_cast<std::size_t>(e)];
  };
  auto fallback = [&]() {
    const Eigen::Matrix<S, N, 1> a = detail::scale_to_feasible(cons, detail::to_x(ws, ws.y));
    const Eigen::Matrix<S, N, 1> b = detail::scale_to_feasible(cons, qdot_ref);
    res.qdot = detail::task_residual(J, v, b) < detail::task_residual(J, v, a) ? b : a;
    res.status = Status::deadline;
    res.active = 0;
  };

  // Phase 1: (1)–(4) with the task as an equality, y = q̇ ⊘ sqrt(w_inv).
  ws.least_squares = false;
  ws.relaxed = false;
  for (int i = 0; i < N; ++i) ws.scale(i) = sqrt(w_inv(i));
  for (int i = 0; i < N; ++i) ws.y(i) = qdot_ref(i) / ws.scale(i);
  detail::GiOutcome out =
      detail::gi_solve(ws, cons, J, v, true, prefer, num_prefer, max_iterations, iterations);
  res.iterations = iterations;
  if (out == detail::GiOutcome::optimal) {
    finish(Status::ok);
  } else if (out == detail::GiOutcome::limit) {
    fallback();
  } else {
    // Phase 2: (5), the task in least squares inside the constraints; if
    // the constraints alone are infeasible, relax them to "do not approach".
    // (H, its factor and y0 do not depend on the relaxation: set up once.)
    if (!detail::setup_least_squares(ws, J, v, qdot_ref, w_inv)) {
      res.status = Status::not_finite_input;
      res.qdot.setZero();
      return res;
    }
    const Eigen::Matrix<S, N, 1> y0 = ws.y;
    for (int attempt = 0; attempt < 2; ++attempt) {
      ws.relaxed = attempt == 1;
      ws.y = y0;
      out = detail::gi_solve(ws, cons, J, v, false, prefer, num_prefer, max_iterations, iterations);
      if (out != detail::GiOutcome::infeasible) break;
    }
    res.recovery_relaxed = ws.relaxed;
    if (out == detail::GiOutcome::optimal)
      finish(Status::task_relaxed);
    else
      fallback();
  }
  res.iterations = iterations;
  res.task_error = detail::task_residual(J, v, res.qdot);
  return res;
}

// ---------------------------------------------------------------------------
// The filter: constraints from the collision model and the joint limits.

/// What one filter call did (also the value of last_valid()).
template <class S, int N>
struct [[nodiscard]] SafetyResult {
  using JointVector = Eigen::Matrix<S, N, 1>;  ///< one value per joint
  /// The command to send: q̇_ref itself when no constraint binds; q̇ = 0
  /// (hold) on an input error.
  JointVector qdot = JointVector::Zero();
  /// ok; task_relaxed (the constraints won, see task_error); deadline
  /// (iteration/capacity bound, feasible fallback); input errors:
  /// not_initialized, not_finite_input, bad_argument.
  Status status = Status::not_initialized;
  bool active = false;            ///< the command differs from q̇_ref
  bool recovery_relaxed = false;  ///< a repulsion/recovery was relaxed to "do not approach"
  int candidate_pairs = 0;        ///< pairs inside the influence distance (damper rows)
  int active_constraints = 0;     ///< inequalities binding at the solution
  int iterations = 0;             ///< add/drop steps of the active-set solver
  int pairs_below_safety = 0;     ///< pairs with d < d_s at q (pushed apart)
  int joints_outside_limits = 0;  ///< joints outside [lower, upper] at q (pushed back)
  int corrections = 0;            ///< verification rounds that tightened a damper
  S task_error = S(0);            ///< |J q̇ − J q̇_ref|
  /// Smallest distance among the pairs evaluated exactly (highest() when
  /// the broad phase culled every pair: all are ≥ d_i).
  S min_distance = Eigen::NumTraits<S>::highest();
  int min_pair = -1;  ///< its pair index
};

/// The filter's part of one control cycle, as a controller's or a cycle
/// runner's per-cycle report carries it (MpcOutput::safety,
/// ports::CycleReport::safety); the full result of the call is the
/// filter's last_valid().
template <class S>
struct SafetyCycle {
  bool applied = false;        ///< the filter ran on this cycle's command
  bool active = false;         ///< it changed the command
  Status status = Status::ok;  ///< its status (an error: the cycle holds)
  int active_constraints = 0;  ///< inequalities binding at its solution
  int corrections = 0;         ///< its verification rounds that tightened a damper
  S task_error = S(0);         ///< |J q̇ − J q̇_ref| (> 0 with task_relaxed)
  /// Smallest pair distance at the cycle's start q (highest(): every pair
  /// beyond d_i).
  S min_distance = Eigen::NumTraits<S>::highest();
};

/// The SafetyCycle of a filter result.
template <class S, int N>
SafetyCycle<S> safety_cycle(const SafetyResult<S, N>& r) {
  SafetyCycle<S> c;
  c.applied = true;
  c.active = r.active;
  c.status = r.status;
  c.active_constraints = r.active_constraints;
  c.corrections = r.corrections;
  c.task_error = r.task_error;
  c.min_distance = r.min_distance;
  return c;
}

/// How close a command comes to each limit over the next period (for
/// reports): all slacks ≥ 0 means the command satisfies the constraints.
template <class S>
struct SafetyMargins {
  /// min over the damper pairs of d + Δt ∂d/∂q q̇ − d_s [m] (linearized
  /// distance after the step above d_s; highest() without damper pairs).
  S distance = Eigen::NumTraits<S>::highest();
  int pair = -1;  ///< its pair index
  /// min over the damper rows of ∂d/∂q q̇ − b [m/s] (the damper's slack).
  S damper = Eigen::NumTraits<S>::highest();
  /// min over joints of the distance of q + Δt q̇ to its nearer position
  /// limit [rad or m] (negative: outside).
  S position = Eigen::NumTraits<S>::highest();
  int position_joint = -1;  ///< its joint
  /// min over joints of max_velocity − |q̇| [rad/s or m/s].
  S speed = Eigen::NumTraits<S>::highest();
  int speed_joint = -1;  ///< its joint
};

/// The safety filter for an N-joint chain, task `Task` (its rows are kept as
/// an equality), collision model `CModel` (not owned) and at most K binding
/// inequalities. A plain struct sized at compile time (sizeof is its RAM):
/// place it in static storage on a controller.
template <class S, int N, class Task, class CModel, int K = 6>
class SafetyFilter {
 public:
  static_assert(is_task_v<Task, S, N>, "Task must be a task space (PositionTask, PoseTask)");
  static_assert(std::is_same<typename CModel::Scalar, S>::value,
                "the collision model must use the same scalar");
  static constexpr int task_rows = Task::dim;                                  ///< M
  static constexpr int num_pairs = CModel::num_pairs;                          ///< NP
  static constexpr int max_active = K;                                         ///< K
  using JointVector = Eigen::Matrix<S, N, 1>;                                  ///< one value per joint
  using TaskJacobian = Eigen::Matrix<S, Task::dim, N>;                         ///< J (M×N)
  using Constraints = SafetyConstraints<S, N, CModel::num_pairs>;              ///< one cycle's constraints
  using Workspace = SafetyQpWorkspace<S, N, Task::dim, CModel::num_pairs, K>;  ///< QP scratch
  using Result = SafetyResult<S, N>;                                           ///< per-call result
  using Options = SafetyOptions<S, N>;                                         ///< parameters

  /// Set up: validates the options and the collision model, clears the
  /// warm start and the last valid output.
  [[nodiscard]] Status init(const CModel& cmodel, const Options& options) {
    const Status so = options.validate();
    if (so != Status::ok) return so;
    const Status sc = cmodel.validate();
    if (sc != Status::ok) return sc;
    cmodel_ = &cmodel;
    options_ = options;
    reset();
    initialized_ = true;
    return Status::ok;
  }

  /// True after a successful init().
  bool initialized() const { return initialized_; }

  /// Clears the warm start and the last valid output.
  void reset() {
    num_prefer_ = 0;
    last_ = Result{};
  }

  /// Filters q̇_ref at q for a command held for dt: computes FK, the task
  /// Jacobian and the pair distances itself (broad phase against d_i).
  Result apply(const ChainModel<S, N>& model, const JointVector& q, const JointVector& qdot_ref,
               const S& dt) {
    if (!initialized_) return fail(Status::not_initialized);
    const Status fs = forward_kinematics(model, fk_, q);
    if (fs != Status::ok) return fail(fs);
    tool_jacobian(model, fk_, J6_);
    Task::select(J6_, J_);
    return apply(model, fk_, J_, q, qdot_ref, dt);
  }

  /// Filters q̇_ref with the caller's FK at q and task Jacobian J (the local
  /// IK has both); distances are evaluated here (broad phase against d_i).
  template <class DerivedJ>
  Result apply(const ChainModel<S, N>& model, const ChainData<S, N>& fk, const Eigen::MatrixBase<DerivedJ>& J,
               const JointVector& q, const JointVector& qdot_ref, const S& dt) {
    const Status s = check_inputs(fk, J, q, qdot_ref, dt);
    if (s != Status::ok) return fail(s);
    q_ = q;
    const Status c = collect_pairs(model, fk, dt, [&](int k, Proximity<S>& pr) {
      pr = detail::pair_proximity(*cmodel_, ends_a_, ends_b_, k);
    });
    if (c != Status::ok) return fail(c);
    return solve(model, fk, J, qdot_ref, dt);
  }

  /// As above with the caller's distance evaluation `cdata`
  /// (collision_distances at the same fk): shares one evaluation per cycle.
  template <class DerivedJ>
  Result apply(const ChainModel<S, N>& model, const ChainData<S, N>& fk,
               const CollisionData<S, CModel::num_link_bodies, CModel::num_pairs>& cdata,
               const Eigen::MatrixBase<DerivedJ>& J, const JointVector& q, const JointVector& qdot_ref,
               const S& dt) {
    const Status s = check_inputs(fk, J, q, qdot_ref, dt);
    if (s != Status::ok) return fail(s);
    if (cdata.status != Status::ok) return fail(cdata.status);
    q_ = q;
    const Status c = collect_pairs(
        model, fk, dt, [&](int k, Proximity<S>& pr) { pr = cdata.pair[static_cast<std::size_t>(k)]; });
    if (c != Status::ok) return fail(c);
    return solve(model, fk, J, qdot_ref, dt);
  }

  /// Slacks of a command against the constraints of the last successful
  /// call (same q, distances and dt): how close it comes to each limit.
  SafetyMargins<S> margins(const ChainModel<S, N>& model, const JointVector& qdot) const {
    SafetyMargins<S> m;
    using std::abs;
    for (int k = 0; k < cons_.count; ++k) {
      const auto u = static_cast<std::size_t>(k);
      const S rate = cons_.row[u].dot(qdot);
      const S lin = distance_[u] + dt_ * rate - options_.safety_distance;
      if (lin < m.distance) {
        m.distance = lin;
        m.pair = cons_.tag[u];
      }
      m.damper = min_of(m.damper, S(rate - cons_.bound[u]));
    }
    for (int i = 0; i < N; ++i) {
      const S qn = q_(i) + dt_ * qdot(i);
      const S pos = min_of(S(model.upper(i) - qn), S(qn - model.lower(i)));
      if (pos < m.position) {
        m.position = pos;
        m.position_joint = i;
      }
      const S sp = model.max_velocity(i) - abs(qdot(i));
      if (sp < m.speed) {
        m.speed = sp;
        m.speed_joint = i;
      }
    }
    return m;
  }

  /// The result of the last successful call.
  const Result& last_valid() const { return last_; }
  /// The options given to init().
  const Options& options() const { return options_; }
  /// The constraints of the last call (for reports and tests).
  const Constraints& constraints() const { return cons_; }

 private:
  template <class DerivedJ>
  Status check_inputs(const ChainData<S, N>& fk, const Eigen::MatrixBase<DerivedJ>& J, const JointVector& q,
                      const JointVector& qdot_ref, const S& dt) const {
    static_assert(DerivedJ::RowsAtCompileTime == Task::dim && DerivedJ::ColsAtCompileTime == N,
                  "J must be the M×N task Jacobian");
    if (!initialized_) return Status::not_initialized;
    if (!all_finite(q) || !all_finite(qdot_ref) || !all_finite(J) || !is_finite(dt))
      return Status::not_finite_input;
    if (!(S(0) < dt)) return Status::bad_argument;
    if (!fk.valid) return Status::not_initialized;
    return Status::ok;
  }

  /// Hold (q̇ = 0) with an error status; last_valid() is kept.
  Result fail(Status s) const {
    Result r;  // q̇ = 0 (Result's default)
    r.status = s;
    return r;
  }

  /// Box rows (4), then the damper rows (3) of every pair with d < d_i.
  /// `proximity(k, pr)` supplies the exact result of pair k.
  template <class Proximity_>
  Status collect_pairs(const ChainModel<S, N>& model, const ChainData<S, N>& fk, const S& dt,
                       Proximity_&& proximity) {
    constexpr int NB = CModel::num_bodies;
    const S inv_dt = S(1) / dt;
    const S kq = min_of(options_.joint_damper_gain, inv_dt);
    const S kc = damper_gain(dt);
    cons_.count = 0;
    result_ = Result{};
    // (4): speed and position limits.
    for (int i = 0; i < N; ++i) {
      S lo = Eigen::NumTraits<S>::lowest(), hi = Eigen::NumTraits<S>::highest();
      if (options_.joint_speed_limits) {
        lo = -model.max_velocity(i);
        hi = model.max_velocity(i);
      }
      if (options_.joint_position_limits) {
        hi = min_of(hi, S(kq * (model.upper(i) - q_(i))));
        lo = max_of(lo, S(kq * (model.lower(i) - q_(i))));
        if (q_(i) < model.lower(i) || model.upper(i) < q_(i)) ++result_.joints_outside_limits;
        if (hi < lo) {  // recovery faster than the speed limit: the speed limit wins
          if (model.upper(i) < q_(i))
            hi = lo;
          else
            lo = hi;
        }
      }
      cons_.lower(i) = lo;
      cons_.upper(i) = hi;
    }
    // (3): broad phase (detail::bounding_spheres, as CollisionCost), then
    // the exact distance and the gradient of every pair inside d_i.
    detail::link_body_endpoints(*cmodel_, fk, ends_a_, ends_b_);
    std::array<Vector3<S>, static_cast<std::size_t>(NB)> mid;
    std::array<S, static_cast<std::size_t>(NB)> rho;
    detail::bounding_spheres(*cmodel_, ends_a_, ends_b_, mid, rho);
    for (int k = 0; k < CModel::num_pairs; ++k) {
      const CollisionPair& pair = cmodel_->pairs[static_cast<std::size_t>(k)];
      if (detail::spheres_apart(pair, mid, rho, options_.influence_distance)) continue;
      Proximity<S> pr;
      proximity(k, pr);
      if (pr.status == Status::not_finite_input) return Status::not_finite_input;
      if (pr.distance < result_.min_distance) {
        result_.min_distance = pr.distance;
        result_.min_pair = k;
      }
      if (!(pr.distance < options_.influence_distance)) continue;
      JointVector g = JointVector::Zero();
      detail::add_pair_gradient(*cmodel_, model, fk, pair, pr, S(1), g);
      const S excess = pr.distance - options_.safety_distance;
      if (excess < S(0)) ++result_.pairs_below_safety;
      distance_[static_cast<std::size_t>(cons_.count)] = pr.distance;
      (void)cons_.add(g, S(-kc * excess), static_cast<std::int16_t>(k));  // NC = pairs: never full
    }
    return Status::ok;
  }

  /// Warm start: the previous cycle's binding constraints, mapped from their
  /// tags (pair index / box side) to this cycle's numbering.
  int warm_start(std::array<int, static_cast<std::size_t>(K)>& prefer) const {
    int np = 0;
    for (int p = 0; p < num_prefer_; ++p) {
      const int tag = prefer_tag_[static_cast<std::size_t>(p)];
      if (tag >= CModel::num_pairs) {
        prefer[static_cast<std::size_t>(np++)] = tag;  // box sides keep their number
        continue;
      }
      for (int k = 0; k < cons_.count; ++k)
        if (cons_.tag[static_cast<std::size_t>(k)] == tag) {
          prefer[static_cast<std::size_t>(np++)] = k;
          break;
        }
    }
    return np;
  }

  /// True distances at q + Δt x. For every pair below its target there (d_s;
  /// for a pair below d_s at q the damper's recovery d + Δt κ_c (d_s − d)),
  /// the damper row is tightened (or added, for a pair that was outside d_i
  /// at q) so that its linearized prediction exceeds the target by 1.25
  /// times the observed gap between prediction and truth (the second-order
  /// term of the motion). Returns the number of such pairs, −1 on a
  /// non-finite value.
  int verify_and_tighten(const ChainModel<S, N>& model, const ChainData<S, N>& fk, const JointVector& x,
                         const S& dt) {
    constexpr int NL = CModel::num_link_bodies;
    constexpr int NB = CModel::num_bodies;
    const JointVector qn = q_ + dt * x;
    if (forward_kinematics(model, fk_next_, qn) != Status::ok) return -1;
    std::array<Vector3<S>, static_cast<std::size_t>(NL)> an, bn;
    detail::link_body_endpoints(*cmodel_, fk_next_, an, bn);
    std::array<Vector3<S>, static_cast<std::size_t>(NB)> mid;
    std::array<S, static_cast<std::size_t>(NB)> rho;
    detail::bounding_spheres(*cmodel_, an, bn, mid, rho);
    const S ds = options_.safety_distance;
    const S kc = damper_gain(dt);
    int violations = 0;
    for (int k = 0; k < CModel::num_pairs; ++k) {
      const CollisionPair& pair = cmodel_->pairs[static_cast<std::size_t>(k)];
      if (detail::spheres_apart(pair, mid, rho, ds)) continue;
      const Proximity<S> next = detail::pair_proximity(*cmodel_, an, bn, k);
      if (next.status == Status::not_finite_input) return -1;
      if (!(next.distance < ds)) continue;
      int row = -1;
      for (int c = 0; c < cons_.count; ++c)
        if (cons_.tag[static_cast<std::size_t>(c)] == k) row = c;
      // What the damper (3) promises for this pair after the step: d_s, or
      // for a pair already below d_s at q the linearized recovery
      // d + Δt κ_c (d_s − d) (≤ d_s; κ_c Δt ≤ 1). Deviation from asking for
      // d_s there as well: one period cannot always undo a deep
      // penetration (a drive that lagged, a start inside d_s), and asking
      // for it would end in the hold below instead of the recovery.
      S target = ds;
      if (row >= 0 && distance_[static_cast<std::size_t>(row)] < ds) {
        const S d = distance_[static_cast<std::size_t>(row)];
        target = d + dt * kc * (ds - d);
        // Such a pair is accepted when it does not approach (the "do not
        // approach" of the relaxed recovery, (3) with b ← min(b, 0)): a
        // recovery slower than the linearized one is still a recovery, and
        // a pair that no joint can move (its row is ignored by the QP, e.g.
        // two bodies on the same link chain segment) must not make the
        // filter hold forever. The tolerance covers the rounding of FK.
        using std::abs;
        const S tol = cst<S>(64) * Eigen::NumTraits<S>::epsilon() * (S(1) + abs(d));
        if (!(next.distance < d - tol)) continue;
      }
      if (!(next.distance < target)) continue;
      ++violations;
      if (row < 0) {  // entered from outside d_i within one period
        const Proximity<S> now = detail::pair_proximity(*cmodel_, ends_a_, ends_b_, k);
        JointVector g = JointVector::Zero();
        detail::add_pair_gradient(*cmodel_, model, fk, pair, now, S(1), g);
        row = cons_.count;
        distance_[static_cast<std::size_t>(row)] = now.distance;
        (void)cons_.add(g, S(-kc * (now.distance - ds)), static_cast<std::int16_t>(k));  // (row < 0: room)
      }
      const auto ur = static_cast<std::size_t>(row);
      const S lin = distance_[ur] + dt * cons_.row[ur].dot(x);
      const S gap = max_of(S(lin - next.distance), S(0));
      const S needed = (target - distance_[ur] + cst<S>(1.25) * gap) / dt;
      cons_.bound[ur] = max_of(cons_.bound[ur], needed);
    }
    return violations;
  }

  /// The QP of this cycle from q̇_ref (warm-started), task velocity v = J q̇_ref.
  template <class DerivedJ>
  SafetyQpResult<S, N, K> run_qp(const Eigen::MatrixBase<DerivedJ>& J,
                                 const Eigen::Matrix<S, Task::dim, 1>& v, const JointVector& qdot_ref) {
    std::array<int, static_cast<std::size_t>(K)> prefer{};
    const int np = warm_start(prefer);
    return solve_safety_qp(ws_, cons_, J, v, qdot_ref, options_.w_inv, options_.max_iterations, prefer.data(),
                           np);
  }

  /// Passthrough check, the QP, the verification of the next step; stores
  /// the warm start and the last valid result.
  template <class DerivedJ>
  Result solve(const ChainModel<S, N>& model, const ChainData<S, N>& fk, const Eigen::MatrixBase<DerivedJ>& J,
               const JointVector& qdot_ref, const S& dt) {
    Result r = result_;
    SafetyQpResult<S, N, K> qp;
    qp.status = Status::ok;
    JointVector x = qdot_ref;
    int iterations = 0;
    Eigen::Matrix<S, Task::dim, 1> v;  // the task velocity the QP keeps, J q̇_ref
    for (int j = 0; j < Task::dim; ++j) {
      S s = S(0);
      for (int i = 0; i < N; ++i) s += J.coeff(j, i) * qdot_ref(i);
      v(j) = s;
    }
    if (!satisfies_exactly(qdot_ref)) {
      qp = run_qp(J, v, qdot_ref);
      if (is_error(qp.status)) return fail(qp.status);
      iterations += qp.iterations;
      x = qp.qdot;
    }
    if (options_.verify_next_step) {
      for (int round = 0;; ++round) {
        const int bad = verify_and_tighten(model, fk, x, dt);
        if (bad < 0) return fail(Status::not_finite_input);
        if (bad == 0) break;
        ++r.corrections;
        if (round == options_.max_corrections) {
          x.setZero();  // hold: q̇ = 0 does not bring any pair closer
          qp.status = Status::deadline;
          qp.active = 0;
          qp.task_error = detail::task_residual(J, Eigen::Matrix<S, Task::dim, 1>(J * qdot_ref), x);
          break;
        }
        qp = run_qp(J, v, qdot_ref);
        if (is_error(qp.status)) return fail(qp.status);
        iterations += qp.iterations;
        x = qp.qdot;
      }
    }
    r.candidate_pairs = cons_.count;  // one damper row per pair inside d_i (verification may add rows)
    r.qdot = x;
    r.status = qp.status;
    r.active = !(x == qdot_ref);
    r.recovery_relaxed = qp.recovery_relaxed;
    r.active_constraints = qp.active;
    r.iterations = iterations;
    r.task_error = qp.task_error;
    num_prefer_ = 0;
    for (int e = 0; e < qp.active; ++e) {
      const int c = qp.active_constraints[static_cast<std::size_t>(e)];
      prefer_tag_[static_cast<std::size_t>(num_prefer_++)] =
          c < CModel::num_pairs ? cons_.tag[static_cast<std::size_t>(c)] : c;
    }
    dt_ = dt;
    last_ = r;
    return r;
  }

  /// κ_c = min(ξ/(d_i − d_s), 1/Δt).
  S damper_gain(const S& dt) const {
    return min_of(S(options_.damper_speed / (options_.influence_distance - options_.safety_distance)),
                  S(S(1) / dt));
  }

  /// True when x satisfies every constraint of this cycle exactly.
  bool satisfies_exactly(const JointVector& x) const {
    for (int i = 0; i < N; ++i)
      if (x(i) < cons_.lower(i) || cons_.upper(i) < x(i)) return false;
    for (int k = 0; k < cons_.count; ++k) {
      const auto u = static_cast<std::size_t>(k);
      if (cons_.row[u].dot(x) < cons_.bound[u]) return false;
    }
    return true;
  }

  const CModel* cmodel_ = nullptr;
  Options options_{};
  bool initialized_ = false;
  ChainData<S, N> fk_{};
  ChainData<S, N> fk_next_{};
  ToolJacobian<S, N> J6_ = ToolJacobian<S, N>::Zero();
  TaskJacobian J_ = TaskJacobian::Zero();
  std::array<Vector3<S>, static_cast<std::size_t>(CModel::num_link_bodies)> ends_a_{};
  std::array<Vector3<S>, static_cast<std::size_t>(CModel::num_link_bodies)> ends_b_{};
  Constraints cons_{};
  std::array<S, static_cast<std::size_t>(CModel::num_pairs)> distance_{};
  Workspace ws_{};
  JointVector q_ = JointVector::Zero();
  S dt_ = S(0);
  Result result_{};
  Result last_{};
  std::array<int, static_cast<std::size_t>(K)> prefer_tag_{};
  int num_prefer_ = 0;
};

}  // namespace predik
