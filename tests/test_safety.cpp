// SPDX-License-Identifier: Apache-2.0
// Tests of predik/safety.hpp, the hard safety filter on the joint-velocity
// command:
//   * the QP against an independent solution: brute force over all active
//     sets, each equality-constrained QP solved with Eigen's dynamic-size
//     complete orthogonal decomposition (task kept and task relaxed);
//   * bit-identical passthrough, the relaxed task with its task error, the
//     deadline fallback (feasible), NaN/Inf inputs, joint position and speed
//     limits, zero allocations, float and Q12_20 next to double;
//   * closed loop on crops9_self_collision (min-norm, local, MPC 0.15 s /
//     0.5 s / 2 s on both levels, 1 CG iteration per cycle) with the
//     filtered command executed: d ≥ d_s for every pair at every step;
//   * randomised planar4 and crops9 variants, and a task path that goes
//     through the obstacle.
// Figures are printed with MESSAGE (`./build/host/tests/test_safety -s |
// grep MESSAGE`); docs/safety.md quotes them.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "predik/fixed_eigen.hpp"
#include "predik/local_ik.hpp"
#include "predik/mpc.hpp"
#include "predik/robots/scenarios.hpp"
#include "predik/safety.hpp"
#include "support/alloc_guard.hpp"
#include "support/bits.hpp"
#include "support/random.hpp"
#include "support/sanitizer.hpp"

using namespace predik;
using scenarios::Crops9SelfCollision;
using scenarios::Planar4Obstacle;

namespace {

using predik::test::Rng;
using predik::test::same_bits;

using Xd = Eigen::VectorXd;
using Md = Eigen::MatrixXd;

// ---------------------------------------------------------------------------
// Independent reference: brute force over the active sets.

/// min ½ xᵀHx + cᵀx  s.t.  E x = e (rows of E possibly dependent) by the
/// KKT system and a complete orthogonal decomposition; false when the
/// equalities are inconsistent.
bool solve_equality_qp(const Md& H, const Xd& c, const Md& E, const Xd& e, Xd& x) {
  const Eigen::Index n = H.rows(), m = E.rows();
  Md K = Md::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = H;
  K.topRightCorner(n, m) = E.transpose();
  K.bottomLeftCorner(m, n) = E;
  Xd rhs(n + m);
  rhs << -c, e;
  const Xd sol = K.completeOrthogonalDecomposition().solve(rhs);
  if ((K * sol - rhs).norm() > 1e-9 * (1.0 + rhs.norm())) return false;
  x = sol.head(n);
  return true;
}

/// The QP  min ½ xᵀHx + cᵀx  s.t.  J x = v (when with_task), A x ≥ b, by
/// trying every subset of at most max_active inequality rows as equalities
/// and keeping the best feasible point. False when nothing is feasible.
bool brute_force_qp(const Md& H, const Xd& c, const Md& J, const Xd& v, bool with_task, const Md& A,
                    const Xd& b, int max_active, Xd& best) {
  const int rows = static_cast<int>(A.rows());
  double best_f = std::numeric_limits<double>::infinity();
  bool found = false;
  for (unsigned mask = 0; mask < (1u << rows); ++mask) {
    int count = 0;
    for (int r = 0; r < rows; ++r) count += (mask >> r) & 1u;
    if (count > max_active) continue;
    const Eigen::Index m = (with_task ? J.rows() : 0) + count;
    Md E(m, H.rows());
    Xd e(m);
    Eigen::Index k = 0;
    if (with_task) {
      E.topRows(J.rows()) = J;
      e.head(J.rows()) = v;
      k = J.rows();
    }
    for (int r = 0; r < rows; ++r)
      if ((mask >> r) & 1u) {
        E.row(k) = A.row(r);
        e(k) = b(r);
        ++k;
      }
    Xd x;
    if (!solve_equality_qp(H, c, E, e, x)) continue;
    if (((A * x - b).array() < -1e-9).any()) continue;
    const double f = 0.5 * x.dot(H * x) + c.dot(x);
    if (f < best_f) {
      best_f = f;
      best = x;
      found = true;
    }
  }
  return found;
}

/// All constraints of a SafetyConstraints as dense rows A x ≥ b (general
/// rows, then upper and lower bound of every joint with a finite bound).
template <int N, int NC>
void dense_constraints(const SafetyConstraints<double, N, NC>& cons, Md& A, Xd& b) {
  std::vector<Xd> rows;
  std::vector<double> bounds;
  for (int k = 0; k < cons.count; ++k) {
    rows.push_back(cons.row[static_cast<std::size_t>(k)]);
    bounds.push_back(cons.bound[static_cast<std::size_t>(k)]);
  }
  for (int i = 0; i < N; ++i) {
    if (cons.upper(i) < 1e9) {
      rows.push_back(-Xd::Unit(N, i));
      bounds.push_back(-cons.upper(i));
    }
    if (cons.lower(i) > -1e9) {
      rows.push_back(Xd::Unit(N, i));
      bounds.push_back(cons.lower(i));
    }
  }
  A.resize(static_cast<Eigen::Index>(rows.size()), N);
  b.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    A.row(static_cast<Eigen::Index>(r)) = rows[r].transpose();
    b(static_cast<Eigen::Index>(r)) = bounds[r];
  }
}

/// Reference solution of the filter's QP: (1)–(4) with the task as an
/// equality when feasible, else (5) with the filter's ε.
template <int N, int M, int NC>
bool reference_solution(const SafetyConstraints<double, N, NC>& cons, const Eigen::Matrix<double, M, N>& J,
                        const Eigen::Matrix<double, M, 1>& v, const Eigen::Matrix<double, N, 1>& x_ref,
                        const Eigen::Matrix<double, N, 1>& w_inv, bool& relaxed, Xd& x) {
  Md A;
  Xd b;
  dense_constraints(cons, A, b);
  const Md W = w_inv.cwiseInverse().asDiagonal();
  relaxed = false;
  if (brute_force_qp(W, -W * x_ref, J, v, true, A, b, N - 1, x)) return true;
  relaxed = true;
  double fro = 0;
  for (int j = 0; j < M; ++j)
    for (int i = 0; i < N; ++i) fro += J(j, i) * J(j, i) * w_inv(i);
  const double eps = std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(fro / N, 1.0);
  const Md H = J.transpose() * J + eps * W;
  const Xd c = -(J.transpose() * v + eps * W * x_ref);
  return brute_force_qp(H, c, J, v, false, A, b, N, x);
}

/// Largest violation of the constraints by x (≤ 0: feasible).
template <int N, int NC>
double max_violation(const SafetyConstraints<double, N, NC>& cons, const Eigen::Matrix<double, N, 1>& x) {
  double worst = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < cons.count; ++k) {
    const auto u = static_cast<std::size_t>(k);
    worst = std::max(worst, cons.bound[u] - cons.row[u].dot(x));
  }
  for (int i = 0; i < N; ++i) worst = std::max({worst, x(i) - cons.upper(i), cons.lower(i) - x(i)});
  return worst;
}

/// A random QP of the filter's shape: task J (M×N), reference x_ref, NC
/// general rows violated or not by x_ref, a speed box; q̇ = 0 feasible.
template <int N, int M, int NC>
void random_problem(Rng& rng, SafetyConstraints<double, N, NC>& cons, Eigen::Matrix<double, M, N>& J,
                    Eigen::Matrix<double, N, 1>& x_ref, Eigen::Matrix<double, N, 1>& w_inv, int rows,
                    int boxed) {
  J = test::random_matrix<Eigen::Matrix<double, M, N>>(rng);
  x_ref = test::random_matrix<Eigen::Matrix<double, N, 1>>(rng, -1.5, 1.5);
  for (int i = 0; i < N; ++i) w_inv(i) = rng.uniform(0.5, 2.0);
  cons.count = 0;
  for (int k = 0; k < rows; ++k) {
    const Eigen::Matrix<double, N, 1> a = test::random_matrix<Eigen::Matrix<double, N, 1>>(rng);
    // b ≤ 0 (q̇ = 0 feasible); x_ref violates the row about half the time.
    const double b = std::min(0.0, a.dot(x_ref) + rng.uniform(-0.6, 0.6) * a.norm());
    REQUIRE(cons.add(a, b, static_cast<std::int16_t>(k)));
  }
  // A speed box on `boxed` joints (the others unbounded: keeps the brute
  // force at 2^(rows + 2·boxed) subsets).
  for (int i = 0; i < N; ++i) {
    const double vmax = rng.uniform(0.4, 2.0);
    cons.lower(i) = i < boxed ? -vmax : -1e10;
    cons.upper(i) = i < boxed ? vmax : 1e10;
  }
}

template <int N, int M, int NC, int K>
void compare_with_brute_force(std::uint64_t seed, int problems, int rows, int boxed, const char* name,
                              double near_dependent = 0) {
  Rng rng(seed);
  int kept = 0, relaxed_count = 0, passthrough = 0;
  double max_err = 0, max_task_err = 0, worst_violation = -1;
  static SafetyQpWorkspace<double, N, M, NC, K> ws;
  for (int it = 0; it < problems; ++it) {
    SafetyConstraints<double, N, NC> cons;
    Eigen::Matrix<double, M, N> J;
    Eigen::Matrix<double, N, 1> x_ref, w_inv;
    random_problem<N, M, NC>(rng, cons, J, x_ref, w_inv, rows, boxed);
    if (near_dependent > 0) {
      // Rows that are nearly linearly dependent (relative distance
      // near_dependent): row 0 on the span of the task rows, row 1 on row
      // 2 — where one Gram–Schmidt pass loses orthogonality and the
      // solver's re-orthogonalization must step in.
      Eigen::Matrix<double, N, 1> on_task = Eigen::Matrix<double, N, 1>::Zero();
      for (int j = 0; j < M; ++j) on_task += rng.uniform(-1.0, 1.0) * J.row(j).transpose();
      cons.row[0] =
          on_task + near_dependent * on_task.norm() * test::random_matrix<Eigen::Matrix<double, N, 1>>(rng);
      if (rows >= 3)
        cons.row[1] = cons.row[2] + near_dependent * cons.row[2].norm() *
                                        test::random_matrix<Eigen::Matrix<double, N, 1>>(rng);
    }
    const Eigen::Matrix<double, M, 1> v = J * x_ref;
    const auto res = solve_safety_qp(ws, cons, J, v, x_ref, w_inv, 100);
    bool relaxed = false;
    Xd x_bf;
    REQUIRE(reference_solution<N, M, NC>(cons, J, v, x_ref, w_inv, relaxed, x_bf));
    CAPTURE(it);
    REQUIRE(res.status == (relaxed ? Status::task_relaxed : Status::ok));
    const double err = (res.qdot - x_bf).cwiseAbs().maxCoeff();
    max_err = std::max(max_err, err);
    worst_violation = std::max(worst_violation, max_violation(cons, res.qdot));
    const double task_err = (J * x_bf - v).norm();
    if (near_dependent > 0) {
      // Nearly dependent rows make the minimizer ill-conditioned (the
      // solver and the brute force differ by up to ~1e-3 in q̇, both in
      // double), but not the optimum itself: the same task error and, with
      // the task kept, the same objective ½‖q̇ − q̇_ref‖²_W, both feasible.
      const auto f = [&](const Eigen::Matrix<double, N, 1>& x) {
        return 0.5 * (x - x_ref).cwiseAbs2().cwiseQuotient(w_inv).sum();
      };
      CHECK(max_violation(cons, res.qdot) < 1e-10);
      CHECK(std::abs(res.task_error - task_err) < 1e-6 * (1.0 + task_err));
      if (!relaxed) CHECK(std::abs(f(res.qdot) - f(x_bf)) < 1e-8 * (1.0 + f(x_bf)));
    } else {
      CHECK(err < 1e-7);
      CHECK(max_violation(cons, res.qdot) < 1e-12);
      CHECK(std::abs(res.task_error - task_err) < 1e-7);
    }
    if (relaxed) {
      ++relaxed_count;
      max_task_err = std::max(max_task_err, task_err);
    } else {
      ++kept;
      CHECK(res.task_error < 1e-9);
    }
    if (res.active == 0 && res.qdot == x_ref) ++passthrough;
  }
  MESSAGE(std::string(name) << ": " << problems << " random QPs vs brute force over active sets: " << kept
                            << " with the task kept, " << relaxed_count << " relaxed (largest task error "
                            << max_task_err << "), " << passthrough << " unconstrained; max |q̇ − q̇_bf| = "
                            << max_err << ", largest constraint violation " << worst_violation);
}

// ---------------------------------------------------------------------------
// Closed-loop runs with the filter.

/// What a run is judged by.
struct Figures {
  double cost = 0;         ///< Φ = h Σ (q̇ᵀq̇ + C(q))
  double peak_energy = 0;  ///< max E
  double min_distance = 1e9;
  double max_position_error = 0;
  double max_orientation_error = 0;
  double max_speed_ratio = 0;        ///< max_i |q̇_i| / max_velocity_i
  double max_limit_excess = -1e9;    ///< max over joints of the distance outside [lower, upper]
  double max_linearization_gap = 0;  ///< max (linearized − true) distance after a filtered step
  int active_cycles = 0;
  int relaxed_cycles = 0;
  int deadline_cycles = 0;
  int error_cycles = 0;
  int steps = 0;
  bool ok = true;
};

template <class Sc>
struct Recorder {
  using S = typename Sc::Scalar;
  using JV = typename Sc::JointVector;
  const Sc& sc;
  Figures fig{};

  double min_distance(const JV& q) const {
    ChainData<S, Sc::dof> fk;
    REQUIRE(forward_kinematics(sc.model, fk, q) == Status::ok);
    typename Sc::CData cd;
    REQUIRE(collision_distances(sc.collision, sc.model, fk, cd) == Status::ok);
    return cd.min_distance;
  }
  void add(const S& t, const JV& q, const JV& qdot) {
    ChainData<S, Sc::dof> fk;
    REQUIRE(forward_kinematics(sc.model, fk, q) == Status::ok);
    typename Sc::CData cd;
    REQUIRE(collision_distances(sc.collision, sc.model, fk, cd) == Status::ok);
    fig.min_distance = std::min(fig.min_distance, static_cast<double>(cd.min_distance));
    const PathSample<S> ref = sc.path.sample(t);
    fig.max_position_error = std::max(
        fig.max_position_error,
        static_cast<double>((ref.p - fk.tool.p).template head < Sc::Task::dim < 3 ? 2 : 3 > ().norm()));
    if constexpr (Sc::Task::dim == 6) {
      const Vector3<S> w = so3_log(Matrix3<S>(fk.tool.R.transpose() * ref.R));
      fig.max_orientation_error = std::max(fig.max_orientation_error, static_cast<double>(w.norm()));
    }
    fig.peak_energy = std::max(fig.peak_energy, static_cast<double>(Sc::pseudoenergy(qdot)));
    JV g = JV::Zero();
    fig.cost += static_cast<double>(sc.h * (qdot.squaredNorm() + sc.cost.add(sc.model, fk, q, g)));
    for (int i = 0; i < Sc::dof; ++i) {
      fig.max_speed_ratio = std::max(fig.max_speed_ratio, std::abs(qdot(i)) / sc.model.max_velocity(i));
      fig.max_limit_excess =
          std::max({fig.max_limit_excess, q(i) - sc.model.upper(i), sc.model.lower(i) - q(i)});
    }
    ++fig.steps;
  }
  void final_state(const JV& q) {
    fig.min_distance = std::min(fig.min_distance, min_distance(q));
    for (int i = 0; i < Sc::dof; ++i)
      fig.max_limit_excess =
          std::max({fig.max_limit_excess, q(i) - sc.model.upper(i), sc.model.lower(i) - q(i)});
  }
  void count(const SafetyResult<S, Sc::dof>& r) {
    if (r.active) ++fig.active_cycles;
    if (r.status == Status::task_relaxed) ++fig.relaxed_cycles;
    if (r.status == Status::deadline) ++fig.deadline_cycles;
    if (is_error(r.status)) ++fig.error_cycles;
  }
};

template <class Sc, int K = 6>
using FilterFor = SafetyFilter<typename Sc::Scalar, Sc::dof, typename Sc::Task, typename Sc::CModel, K>;

template <class Sc>
SafetyOptions<typename Sc::Scalar, Sc::dof> filter_options(double d_s, double d_i) {
  SafetyOptions<typename Sc::Scalar, Sc::dof> opt;
  opt.safety_distance = d_s;
  opt.influence_distance = d_i;
  return opt;
}

/// Gap between the linearized distance the filter guaranteed and the true
/// distance after the step (> 0: the true distance is smaller).
template <class Sc, class Filter>
double linearization_gap(const Sc& sc, const Filter& filter, const typename Sc::JointVector& q_next,
                         const typename Sc::JointVector& qdot) {
  const auto& cons = filter.constraints();
  if (cons.count == 0) return 0.0;
  ChainData<double, Sc::dof> fk;
  REQUIRE(forward_kinematics(sc.model, fk, q_next) == Status::ok);
  typename Sc::CData cd;
  REQUIRE(collision_distances(sc.collision, sc.model, fk, cd) == Status::ok);
  const auto m = filter.margins(sc.model, qdot);
  // Linearized distance after the step of the tightest pair vs its true one.
  const double lin = m.distance + filter.options().safety_distance;
  return lin - cd.pair[static_cast<std::size_t>(m.pair)].distance;
}

/// min-norm (alpha = 0, NoCost) or local (alpha = 1) with local_ik_step and
/// the filter, or without it (filter == nullptr).
template <class Sc, class Filter>
Figures run_local_with(const Sc& sc, double alpha, Filter* filter) {
  using S = typename Sc::Scalar;
  LocalIkData<S, Sc::dof, typename Sc::Task> data;
  auto params = sc.params;
  params.alpha = alpha;
  typename Sc::JointVector q = sc.q0, qn, qd;
  Recorder<Sc> rec{sc};
  for (int k = 0; k < sc.steps; ++k) {
    const S t = sc.h * k;
    Status s;
    if (filter != nullptr) {
      s = alpha == 0 ? local_ik_step<typename Sc::Task>(sc.model, data, sc.path.sample(t), q, sc.h, params,
                                                        NoCost{}, *filter, qn, qd)
                     : local_ik_step<typename Sc::Task>(sc.model, data, sc.path.sample(t), q, sc.h, params,
                                                        sc.cost, *filter, qn, qd);
      rec.count(filter->last_valid());
    } else {
      s = alpha == 0 ? local_ik_step<typename Sc::Task>(sc.model, data, sc.path.sample(t), q, sc.h, params,
                                                        NoCost{}, qn, qd)
                     : local_ik_step<typename Sc::Task>(sc.model, data, sc.path.sample(t), q, sc.h, params,
                                                        sc.cost, qn, qd);
    }
    if (is_error(s) && s != Status::joint_limit_violation) {
      rec.fig.ok = false;
      break;
    }
    rec.add(t, q, qd);
    if (filter != nullptr)
      rec.fig.max_linearization_gap =
          std::max(rec.fig.max_linearization_gap, linearization_gap(sc, *filter, qn, qd));
    q = qn;
  }
  rec.final_state(q);
  return rec.fig;
}

/// run_local_with for the default capacity K = 6.
template <class Sc>
Figures run_local(const Sc& sc, double alpha, FilterFor<Sc>* filter) {
  return run_local_with(sc, alpha, filter);
}

/// Closed-loop MPC through MpcController::step with the filter (or the
/// plain step without one): the setpoint it returns is executed. With the
/// filter, out.q = q + h q̇_f and, on the acceleration level, out.u =
/// u_mpc + N(q̇_f − q̇_mpc)/α (docs/safety.md §5: the next cycle starts from
/// the executed state). Also checked here, every cycle: the wiring's rule
/// itself, against the filter's own result.
template <int H, Level L, class Sc>
Figures run_mpc(const Sc& sc, FilterFor<Sc>* filter) {
  using S = typename Sc::Scalar;
  using Ctrl = MpcController<S, Sc::dof, typename Sc::Task, typename Sc::Cost, typename Sc::Path, H, L,
                             KinematicsPolicy::cache>;
  static Ctrl mpc;
  MpcOptions<S> opt;
  opt.iterations_per_cycle = 1;
  // A relaxed task leaves the tool far from the path on purpose: not an
  // unreachable target (the scenario programs do the same with --safety).
  if (filter != nullptr) opt.max_task_error = S(10);
  const double c_a = L == Level::acceleration ? 0.01 : 0.0;
  REQUIRE(mpc.init(scenarios::scenario_ocp(sc, c_a), opt) == Status::ok);
  if (filter != nullptr) filter->reset();
  typename Sc::JointVector q = sc.q0, u = Sc::JointVector::Zero();
  Recorder<Sc> rec{sc};
  for (int k = 0; k < sc.steps; ++k) {
    const S t = sc.h * k;
    const auto out = filter != nullptr ? mpc.step(q, u, t, *filter) : mpc.step(q, u, t);
    // joint_limit_violation with a usable output: the plan left the limits
    // and its setpoint was bounded into them (and filtered): commanded.
    const bool bounded = out.status == Status::joint_limit_violation && out.usable;
    if (is_error(out.status) && !bounded) {
      rec.fig.ok = false;
      break;
    }
    if (filter != nullptr) {
      const auto& r = filter->last_valid();
      rec.count(r);
      CHECK(out.safety.applied);
      CHECK(out.safety.active == r.active);
      if (r.active) {
        // The wiring: the filtered velocity, the configuration it verified,
        // u absorbing the correction (the plan's own u and q̇ come from the
        // workspace, which the filter does not touch).
        const auto& ws = mpc.workspace();
        CHECK(out.qdot == r.qdot);
        CHECK(out.q == (q + sc.h * r.qdot).eval());
        if constexpr (L == Level::acceleration) {
          // u takes the nullspace part N(q̇_f − q̇_plan) of the correction:
          // all of it while the task is kept (J(q̇_f − q̇_plan) = 0).
          const typename Sc::JointVector plan_qdot = (ws.q[1] - ws.q[0]) / sc.h;
          // (Only where the output stage did not bound the plan's setpoint:
          // velocity_limited scales u and q̇, docs/reliability.md.)
          if (r.status == Status::ok && out.status == Status::ok)
            CHECK((out.u - (ws.u[1] + (r.qdot - plan_qdot))).cwiseAbs().maxCoeff() < 1e-9);
        }
      }
      if (r.status != Status::ok && !bounded) CHECK(out.status == r.status);
    }
    rec.add(t, q, out.qdot);
    if (filter != nullptr)
      rec.fig.max_linearization_gap =
          std::max(rec.fig.max_linearization_gap, linearization_gap(sc, *filter, out.q, out.qdot));
    q = out.q;
    u = out.u;
  }
  rec.final_state(q);
  return rec.fig;
}

void report(const std::string& name, const Figures& f) {
  MESSAGE(name << ": Φ " << f.cost << "  peak E " << f.peak_energy << "  min d " << f.min_distance * 1e3
               << " mm  max pos err " << f.max_position_error * 1e3 << " mm  max ori err "
               << f.max_orientation_error * 1e3 << " mrad  filter active " << f.active_cycles << "/"
               << f.steps << "  relaxed " << f.relaxed_cycles << "  deadline " << f.deadline_cycles
               << "  max |q̇|/limit " << f.max_speed_ratio << "  linearization gap "
               << f.max_linearization_gap * 1e6 << " µm" << std::string(f.ok ? "" : "  (FAILED)"));
}

constexpr double kSafety = 0.010;     ///< d_s of the closed-loop runs [m]
constexpr double kInfluence = 0.050;  ///< d_i [m]
// Random populations of the closed-loop tests: full in the host build (the
// README's figures), a tenth under a sanitizer (memory/UB checks only).
constexpr int kPlanarRuns = predik::test::population(200, 20);  ///< planar4 random obstacles
constexpr int kCropsRuns = predik::test::population(100, 10);   ///< crops9 random goals
constexpr int kRandomQps = predik::test::population(200, 50);   ///< random QPs per shape

}  // namespace

// ===========================================================================
// The QP.

TEST_CASE("safety QP: planar shape (N = 4, M = 2) matches brute force over active sets") {
  compare_with_brute_force<4, 2, 3, 6>(11, kRandomQps, 3, 4, "N=4 M=2, 3 rows + speed box on 4 joints");
}

TEST_CASE("safety QP: crops9 shape (N = 9, M = 6) matches brute force over active sets") {
  compare_with_brute_force<9, 6, 4, 6>(12, kRandomQps, 4, 3, "N=9 M=6, 4 rows + speed box on 3 joints");
}

TEST_CASE(
    "safety QP: nearly dependent rows (1e-4 from the task span and from each other) match brute force") {
  compare_with_brute_force<4, 2, 3, 6>(13, kRandomQps, 3, 4, "N=4 M=2, nearly dependent rows", 1e-4);
  compare_with_brute_force<9, 6, 4, 6>(14, kRandomQps, 4, 3, "N=9 M=6, nearly dependent rows", 1e-4);
}

TEST_CASE("safety filter: crops9 closed loop, every method keeps d >= d_s for every pair at every step") {
  using Sc = Crops9SelfCollision<double>;
  static const Sc sc;
  REQUIRE(sc.status == Status::ok);
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  struct Run {
    const char* name;
    Figures off, on;
  };
  std::vector<Run> runs;
  runs.push_back({"min-norm", run_local(sc, 0.0, nullptr), run_local(sc, 0.0, &filter)});
  runs.push_back({"local", run_local(sc, 1.0, nullptr), run_local(sc, 1.0, &filter)});
  runs.push_back({"mpc-velocity 0.15 s", run_mpc<15, Level::velocity>(sc, nullptr),
                  run_mpc<15, Level::velocity>(sc, &filter)});
  runs.push_back({"mpc-acceleration 0.15 s", run_mpc<15, Level::acceleration>(sc, nullptr),
                  run_mpc<15, Level::acceleration>(sc, &filter)});
  runs.push_back({"mpc-velocity 0.5 s", run_mpc<50, Level::velocity>(sc, nullptr),
                  run_mpc<50, Level::velocity>(sc, &filter)});
  runs.push_back({"mpc-acceleration 0.5 s", run_mpc<50, Level::acceleration>(sc, nullptr),
                  run_mpc<50, Level::acceleration>(sc, &filter)});
  runs.push_back({"mpc-velocity 2 s", run_mpc<200, Level::velocity>(sc, nullptr),
                  run_mpc<200, Level::velocity>(sc, &filter)});
  runs.push_back({"mpc-acceleration 2 s", run_mpc<200, Level::acceleration>(sc, nullptr),
                  run_mpc<200, Level::acceleration>(sc, &filter)});
  for (const Run& r : runs) {
    report(std::string("crops9 ") + r.name + ", no filter", r.off);
    report(std::string("crops9 ") + r.name + ", filter d_s 10 mm, d_i 50 mm", r.on);
    CAPTURE(r.name);
    CHECK(r.on.ok);
    CHECK(r.on.steps == sc.steps);
    CHECK(r.on.min_distance >= kSafety);
    CHECK(r.on.error_cycles == 0);
    CHECK(r.on.deadline_cycles == 0);
    CHECK(r.on.max_speed_ratio <= 1.0);
    CHECK(r.on.max_limit_excess <= 0.0);
    // The task is kept: tracking within 1 mm / 1 mrad.
    CHECK(r.on.max_position_error < 1e-3);
    CHECK(r.on.max_orientation_error < 1e-3);
  }
  // The runs the issue names go below d_s without the filter.
  CHECK(runs[0].off.min_distance < 0.0);
  CHECK(runs[2].off.min_distance < 0.0);
  CHECK(runs[3].off.min_distance < 0.0);
  CHECK(runs[5].off.min_distance < 0.0);
  // 2 s horizon: Φ unchanged within 1 %.
  for (std::size_t k = 6; k < 8; ++k) {
    const double rel = std::abs(runs[k].on.cost - runs[k].off.cost) / runs[k].off.cost;
    MESSAGE("crops9 " << std::string(runs[k].name) << ": Φ with / without filter " << runs[k].on.cost << " / "
                      << runs[k].off.cost << " (" << rel * 100 << " %), filter active "
                      << runs[k].on.active_cycles << " cycles");
    CHECK(rel < 0.01);
  }
}

TEST_CASE("safety filter: inactive filter leaves a whole local-IK run bit-identical (planar4 local)") {
  using Sc = Planar4Obstacle<double>;
  static const Sc sc;
  REQUIRE(sc.status == Status::ok);
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  LocalIkData<double, 4, Sc::Task> d1, d2;
  Sc::JointVector q1 = sc.q0, q2 = sc.q0, n1, n2, v1, v2;
  int identical = 0;
  for (int k = 0; k < sc.steps; ++k) {
    const PathSample<double> ref = sc.path.sample(sc.h * k);
    REQUIRE(!is_error(local_ik_step<Sc::Task>(sc.model, d1, ref, q1, sc.h, sc.params, sc.cost, n1, v1)));
    REQUIRE(
        !is_error(local_ik_step<Sc::Task>(sc.model, d2, ref, q2, sc.h, sc.params, sc.cost, filter, n2, v2)));
    REQUIRE(!filter.last_valid().active);
    identical += same_bits(v1, v2) && same_bits(n1, n2);
    q1 = n1;
    q2 = n2;
  }
  CHECK(identical == sc.steps);
}

TEST_CASE("safety filter: local_ik_step never writes a non-finite step; hostile h and references") {
  // Issue 15: an overflowing q_next was reported as joint_limit_violation
  // and written. Now: not_finite_input with the outputs untouched (the
  // caller keeps its last valid solution), h K >= 2 is bad_argument, and
  // whatever is written is finite.
  using Sc = Planar4Obstacle<double>;
  static const Sc sc;
  REQUIRE(sc.status == Status::ok);
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  LocalIkData<double, 4, Sc::Task> data;
  const Sc::JointVector sentinel = Sc::JointVector::Constant(-7.0);
  Sc::JointVector qn = sentinel, qd = sentinel;
  auto params = sc.params;
  // h K = 2: unstable explicit Euler, rejected like the unfiltered step.
  CHECK(local_ik_step<Sc::Task>(sc.model, data, sc.path.sample(0.0), sc.q0, 2.0 / params.gain, params,
                                NoCost{}, filter, qn, qd) == Status::bad_argument);
  CHECK(qn == sentinel);
  params.gain = 0.0;
  const double hs[] = {1e-300, 1e-3, 1.0, 1e10, 1e300, 1.5e308};
  const double speeds[] = {0.0, 1e10, 1e300};
  int written = 0, untouched = 0;
  for (const double h : hs) {
    for (const double v : speeds) {
      PathSample<double> ref = sc.path.sample(0.5);
      ref.v = Eigen::Vector3d(v, -v, 0.0);
      qn = sentinel;
      qd = sentinel;
      const Status s =
          local_ik_step<Sc::Task>(sc.model, data, ref, sc.q0, h, params, NoCost{}, filter, qn, qd);
      CAPTURE(h);
      CAPTURE(v);
      CAPTURE(to_string(s));
      if (qn == sentinel && qd == sentinel) {
        CHECK(is_error(s));
        ++untouched;
      } else {
        CHECK(all_finite(qn));
        CHECK(all_finite(qd));
        CHECK(s != Status::not_finite_input);
        ++written;
      }
    }
  }
  MESSAGE("filtered local_ik_step over " << written + untouched << " hostile (h, speed) pairs: " << written
                                         << " finite steps written, " << untouched
                                         << " errors with outputs untouched");
  CHECK(written > 0);
}

TEST_CASE("safety filter: passthrough is bit-identical, also with pairs inside d_i") {
  using Sc = Crops9SelfCollision<double>;
  static const Sc sc;
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  // Along the min-norm run: wherever the filter is not active, the output
  // is the input, bit for bit; count the cycles with damper rows that pass.
  LocalIkData<double, 9, Sc::Task> data;
  auto params = sc.params;
  params.alpha = 0.0;
  Sc::JointVector q = sc.q0, qd;
  int passthrough = 0, with_rows = 0;
  for (int k = 0; k < sc.steps; ++k) {
    REQUIRE(!is_error(
        local_ik_velocity<Sc::Task>(sc.model, data, sc.path.sample(sc.h * k), q, params, NoCost{}, qd)));
    const auto r = filter.apply(sc.model, data.fk, data.J, q, qd, sc.h);
    REQUIRE(r.status != Status::deadline);
    if (!r.active) {
      CHECK(same_bits(r.qdot, qd));
      CHECK(r.iterations == 0);
      ++passthrough;
      if (r.candidate_pairs > 0) ++with_rows;
    } else {
      CHECK(!(r.qdot == qd));
    }
    q += sc.h * r.qdot;
  }
  MESSAGE("crops9 min-norm + filter: " << passthrough << " of " << sc.steps << " cycles passed through ("
                                       << with_rows << " of them with damper rows)");
  CHECK(passthrough > 100);
  CHECK(with_rows > 0);
}

namespace {

/// Random planar4 variant: obstacle centre within 0.3 m of the path, radius
/// 0.05–0.3 m, rejected when the start configuration is within d_i.
bool place_random_obstacle(Planar4Obstacle<double>& sc, Rng& rng) {
  const Eigen::Vector3d p0(2.2, 1.6, 0.0), p1(2.2, -1.4, 0.0);
  const double s = rng.uniform();
  const double r_off = 0.3 * std::sqrt(rng.uniform()), phi = rng.uniform(0.0, 2.0 * M_PI);
  const Eigen::Vector3d c =
      p0 + s * (p1 - p0) + Eigen::Vector3d(r_off * std::cos(phi), r_off * std::sin(phi), 0);
  sc.collision.obstacles[0] = ObstacleBody<double>::sphere(c, rng.uniform(0.05, 0.3));
  ChainData<double, 4> fk;
  REQUIRE(forward_kinematics(sc.model, fk, sc.q0) == Status::ok);
  Planar4Obstacle<double>::CData cd;
  REQUIRE(collision_distances(sc.collision, sc.model, fk, cd) == Status::ok);
  return cd.min_distance > kInfluence;
}

/// Random crops9 goal: q_B uniform inside the limits with the tool within
/// 0.45 m of the column axis, collision-free with 20 mm to spare; the task
/// line runs from FK(q_A) to FK(q_B) (it may still cross the column).
bool place_random_goal(Crops9SelfCollision<double>& sc, Rng& rng) {
  const Eigen::Matrix<double, 9, 1> qB = test::random_configuration(sc.model, rng, 0.05);
  ChainData<double, 9> fa, fb;
  REQUIRE(forward_kinematics(sc.model, fb, qB) == Status::ok);
  if (fb.tool.p.head<2>().norm() > 0.45 || fb.tool.p.z() < -0.2 || fb.tool.p.z() > 0.5) return false;
  Crops9SelfCollision<double>::CData cd;
  REQUIRE(collision_distances(sc.collision, sc.model, fb, cd) == Status::ok);
  if (cd.min_distance < 0.02) return false;
  REQUIRE(forward_kinematics(sc.model, fa, sc.q0) == Status::ok);
  sc.path = make_line_path<double>(fa.tool.p, fa.tool.R, fb.tool.p, fb.tool.R, 3.0);
  REQUIRE(sc.path.finalize() == Status::ok);
  return true;
}

struct VariantSummary {
  int runs = 0, active_runs = 0, relaxed_runs = 0, relaxed_cycles = 0, deadline_cycles = 0, failed = 0;
  int below_safety_runs = 0;
  double min_distance = 1e9, max_speed_ratio = 0, max_limit_excess = -1e9, max_gap = 0;
  double unfiltered_min = 1e9;
  int unfiltered_collisions = 0;
  void add(const Figures& on, const Figures& off) {
    ++runs;
    active_runs += on.active_cycles > 0;
    relaxed_runs += on.relaxed_cycles > 0;
    relaxed_cycles += on.relaxed_cycles;
    deadline_cycles += on.deadline_cycles;
    failed += !on.ok || on.error_cycles > 0;
    below_safety_runs += on.min_distance < kSafety;
    min_distance = std::min(min_distance, on.min_distance);
    max_speed_ratio = std::max(max_speed_ratio, on.max_speed_ratio);
    max_limit_excess = std::max(max_limit_excess, on.max_limit_excess);
    max_gap = std::max(max_gap, on.max_linearization_gap);
    unfiltered_min = std::min(unfiltered_min, off.min_distance);
    unfiltered_collisions += off.min_distance < 0.0;
  }
  std::string str() const {
    return std::to_string(runs) + " runs: " + std::to_string(unfiltered_collisions) +
           " collide without the filter (min d " + std::to_string(unfiltered_min * 1e3) + " mm); with it " +
           std::to_string(below_safety_runs) + " below d_s, min d " + std::to_string(min_distance * 1e3) +
           " mm, filter active in " + std::to_string(active_runs) + " runs, task relaxed in " +
           std::to_string(relaxed_runs) + " runs (" + std::to_string(relaxed_cycles) + " cycles), deadline " +
           std::to_string(deadline_cycles) + " cycles, failed " + std::to_string(failed) +
           ", max |q̇|/limit " + std::to_string(max_speed_ratio) + ", max limit excess " +
           std::to_string(max_limit_excess) + ", max linearization gap " + std::to_string(max_gap * 1e6) +
           " µm";
  }
};

}  // namespace

TEST_CASE("safety filter: random planar4 obstacles, min-norm and local, d >= d_s at every step") {
  using Sc = Planar4Obstacle<double>;
  static Sc sc;
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  // The same filter without the verification of q + Δt q̇: the linearized
  // guarantee only (reported, not asserted).
  static FilterFor<Sc> linear;
  auto lin_opt = filter_options<Sc>(kSafety, kInfluence);
  lin_opt.verify_next_step = false;
  REQUIRE(linear.init(sc.collision, lin_opt) == Status::ok);
  Rng rng(1401);
  VariantSummary mn, lo, mn_lin;
  while (mn.runs < kPlanarRuns) {
    if (!place_random_obstacle(sc, rng)) continue;
    filter.reset();
    const Figures off = run_local(sc, 0.0, nullptr);
    mn.add(run_local(sc, 0.0, &filter), off);
    linear.reset();
    mn_lin.add(run_local(sc, 0.0, &linear), off);
    filter.reset();
    lo.add(run_local(sc, 1.0, &filter), run_local(sc, 1.0, nullptr));
  }
  MESSAGE("planar4 random obstacles, min-norm: " << mn.str());
  MESSAGE("planar4 random obstacles, local: " << lo.str());
  MESSAGE("planar4 random obstacles, min-norm, verification off: " << mn_lin.str());
  for (const VariantSummary* v : {&mn, &lo}) {
    CHECK(v->below_safety_runs == 0);
    CHECK(v->failed == 0);
    CHECK(v->deadline_cycles == 0);
    CHECK(v->max_speed_ratio <= 1.0);
    CHECK(v->max_limit_excess <= 0.0);
  }
  CHECK(mn.unfiltered_collisions > 0);  // the population contains obstacles in the way
}

TEST_CASE("safety filter: random crops9 goals near the column, min-norm, d >= d_s at every step") {
  using Sc = Crops9SelfCollision<double>;
  static Sc sc;
  // K = 6 (the default) and K = 9 = N: with fewer binding rows than the
  // relaxed task needs, the solver stops at the capacity and returns its
  // feasible fallback (Status::deadline).
  static FilterFor<Sc> filter6;
  static FilterFor<Sc, 9> filter9;
  static FilterFor<Sc> linear;  // K = 6 without the verification (reported only)
  REQUIRE(filter6.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  REQUIRE(filter9.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  auto lin_opt = filter_options<Sc>(kSafety, kInfluence);
  lin_opt.verify_next_step = false;
  REQUIRE(linear.init(sc.collision, lin_opt) == Status::ok);
  Rng rng(1402);
  VariantSummary k6, k9, k6_lin;
  while (k6.runs < kCropsRuns) {
    if (!place_random_goal(sc, rng)) continue;
    filter6.reset();
    filter9.reset();
    linear.reset();
    const Figures off = run_local(sc, 0.0, nullptr);
    k6.add(run_local_with(sc, 0.0, &filter6), off);
    k9.add(run_local_with(sc, 0.0, &filter9), off);
    k6_lin.add(run_local_with(sc, 0.0, &linear), off);
  }
  MESSAGE("crops9 random goals, min-norm, K = 6: " << k6.str());
  MESSAGE("crops9 random goals, min-norm, K = 9: " << k9.str());
  MESSAGE("crops9 random goals, min-norm, K = 6, verification off: " << k6_lin.str());
  for (const VariantSummary* v : {&k6, &k9}) {
    CHECK(v->below_safety_runs == 0);
    CHECK(v->failed == 0);
    CHECK(v->max_speed_ratio <= 1.0);
    CHECK(v->max_limit_excess <= 0.0);
  }
  CHECK(k9.deadline_cycles <= k6.deadline_cycles);
  CHECK(k6.unfiltered_collisions > 0);
}

TEST_CASE("safety filter: the random variants through MpcController::step (acceleration level, 0.15 s)") {
  // The same populations (same seeds) as the two test cases above, with the
  // 0.15 s acceleration-level MPC and the filter in its step() overload.
  static Planar4Obstacle<double> p4;
  static FilterFor<Planar4Obstacle<double>> f4;
  REQUIRE(f4.init(p4.collision, filter_options<Planar4Obstacle<double>>(kSafety, kInfluence)) == Status::ok);
  Rng rng4(1401);
  VariantSummary planar;
  while (planar.runs < kPlanarRuns) {
    if (!place_random_obstacle(p4, rng4)) continue;
    const Figures off = run_mpc<15, Level::acceleration>(p4, nullptr);
    planar.add(run_mpc<15, Level::acceleration>(p4, &f4), off);
  }
  static Crops9SelfCollision<double> c9;
  static FilterFor<Crops9SelfCollision<double>> f9;
  REQUIRE(f9.init(c9.collision, filter_options<Crops9SelfCollision<double>>(kSafety, kInfluence)) ==
          Status::ok);
  Rng rng9(1402);
  VariantSummary crops;
  while (crops.runs < kCropsRuns) {
    if (!place_random_goal(c9, rng9)) continue;
    const Figures off = run_mpc<15, Level::acceleration>(c9, nullptr);
    crops.add(run_mpc<15, Level::acceleration>(c9, &f9), off);
  }
  MESSAGE("planar4 random obstacles, mpc-acceleration 0.15 s: " << planar.str());
  MESSAGE("crops9 random goals, mpc-acceleration 0.15 s, K = 6: " << crops.str());
  for (const VariantSummary* v : {&planar, &crops}) {
    CHECK(v->below_safety_runs == 0);
    CHECK(v->failed == 0);
    CHECK(v->max_speed_ratio <= 1.0);
    CHECK(v->max_limit_excess <= 0.0);
    CHECK(v->unfiltered_collisions > 0);
  }
}

TEST_CASE(
    "safety filter: a task path through the obstacle stops at d_s, relaxes the task, resumes after it") {
  using Sc = Planar4Obstacle<double>;
  static Sc sc;
  // Obstacle on the line x = 2.2, between the start (y = 1.6) and the end (y = −1.4).
  sc.collision.obstacles[0] = ObstacleBody<double>::sphere(Eigen::Vector3d(2.2, 0.2, 0.0), 0.15);
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  LocalIkData<double, 4, Sc::Task> data;
  auto params = sc.params;
  params.alpha = 0.0;
  Sc::JointVector q = sc.q0, qn, qd;
  const int steps = 700;  // 4 s path, then 3 s at the end point
  int relaxed = 0, first_relaxed = -1, last_relaxed = -1;
  double min_d = 1e9, max_task_error = 0, final_error = 0;
  bool finite = true;
  Recorder<Sc> rec{sc};
  for (int k = 0; k < steps; ++k) {
    const double t = sc.h * k;
    const PathSample<double> ref = sc.path.sample(t);
    const Status s = local_ik_step<Sc::Task>(sc.model, data, ref, q, sc.h, params, NoCost{}, filter, qn, qd);
    REQUIRE(!is_error(s));
    finite = finite && all_finite(qn) && all_finite(qd);
    if (s == Status::task_relaxed) {
      ++relaxed;
      if (first_relaxed < 0) first_relaxed = k;
      last_relaxed = k;
      max_task_error = std::max(max_task_error, filter.last_valid().task_error);
      CHECK(filter.last_valid().task_error > 0.0);
    }
    q = qn;
    min_d = std::min(min_d, rec.min_distance(q));
    ChainData<double, 4> fk;
    REQUIRE(forward_kinematics(sc.model, fk, q) == Status::ok);
    final_error = (sc.path.sample(t + sc.h).p - fk.tool.p).head<2>().norm();
  }
  MESSAGE("planar4 path through the obstacle: task relaxed in "
          << relaxed << " cycles (t = " << first_relaxed * 0.01 << " … " << last_relaxed * 0.01
          << " s), largest |J q̇ − v| " << max_task_error << ", min d " << min_d * 1e3
          << " mm, final tracking error " << final_error * 1e3 << " mm");
  CHECK(finite);
  CHECK(relaxed > 10);
  CHECK(min_d >= kSafety);
  CHECK(last_relaxed < steps - 50);  // tracking resumed
  CHECK(final_error < 1e-3);
}

namespace {

/// A crops9 state from the min-norm run where the reference drives into the
/// column (the filter is active there), with its FK, Jacobian and q̇_ref.
struct ActiveState {
  Eigen::Matrix<double, 9, 1> q, qdot_ref;
  Eigen::Matrix<double, 6, 9> J;
};

ActiveState crops9_active_state(const Crops9SelfCollision<double>& sc, int min_active_rows) {
  using Sc = Crops9SelfCollision<double>;
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  LocalIkData<double, 9, Sc::Task> data;
  auto params = sc.params;
  params.alpha = 0.0;
  Sc::JointVector q = sc.q0, qd;
  for (int k = 0; k < sc.steps; ++k) {
    REQUIRE(!is_error(
        local_ik_velocity<Sc::Task>(sc.model, data, sc.path.sample(sc.h * k), q, params, NoCost{}, qd)));
    const auto r = filter.apply(sc.model, data.fk, data.J, q, qd, sc.h);
    if (r.active && r.active_constraints >= min_active_rows) return ActiveState{q, qd, data.J};
    q += sc.h * r.qdot;
  }
  FAIL("no active state found");
  return ActiveState{};
}

}  // namespace

TEST_CASE("safety filter: a pair below d_s that no joint moves does not make the filter hold") {
  // crops9 at q_A: the nearest pair (116 mm) keeps its distance under every
  // joint motion. With d_s = 120 mm it is below d_s from the start; the
  // verification accepts it because it does not approach, so the local IK
  // moves (before, it asked that pair for a recovery no motion gives and
  // held with Status::deadline in every cycle).
  using Sc = Crops9SelfCollision<double>;
  static const Sc sc;
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(0.12, 0.2)) == Status::ok);
  LocalIkData<double, 9, Sc::Task> data;
  Sc::JointVector q = sc.q0, q_next, qd;
  ChainData<double, 9> fk;
  Sc::CData cd;
  REQUIRE(forward_kinematics(sc.model, fk, q) == Status::ok);
  REQUIRE(collision_distances(sc.collision, sc.model, fk, cd) == Status::ok);
  const double d0 = cd.min_distance;
  CHECK(d0 < 0.12);
  int holds = 0;
  double moved = 0, min_d = 1e9;
  for (int k = 0; k < 50; ++k) {
    const Status s = local_ik_step<Sc::Task>(sc.model, data, sc.path.sample(sc.h * k), q, sc.h, sc.params,
                                             sc.cost, filter, q_next, qd);
    REQUIRE(!is_error(s));
    holds += filter.last_valid().status == Status::deadline;
    moved += (q_next - q).norm();
    q = q_next;
    REQUIRE(forward_kinematics(sc.model, fk, q) == Status::ok);
    REQUIRE(collision_distances(sc.collision, sc.model, fk, cd) == Status::ok);
    min_d = std::min(min_d, static_cast<double>(cd.min_distance));
  }
  MESSAGE("crops9, d_s 120 mm with a fixed pair at "
          << d0 * 1e3 << " mm: " << holds << " holds in 50 steps, joint path " << moved << " rad, min d "
          << min_d * 1e3 << " mm");
  CHECK(holds == 0);
  CHECK(moved > 1e-3);
  CHECK(min_d >= d0 - 1e-9);  // no pair came closer than the fixed one
}

TEST_CASE("safety filter: joint speed and position limits are hard bounds") {
  using Sc = Planar4Obstacle<double>;
  static const Sc sc;
  static FilterFor<Sc> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  // Speed: a reference at 2× the limit on joint 0.
  Sc::JointVector q = sc.q0, ref(6.0, -0.2, 0.1, 0.0);
  auto r = filter.apply(sc.model, q, ref, sc.h);
  CHECK(r.active);
  CHECK(std::abs(r.qdot(0)) == doctest::Approx(3.0).epsilon(1e-12));
  CHECK(r.qdot.cwiseAbs().maxCoeff() <= 3.0);
  // Position: joint 1 0.01 rad below its upper limit (π), pushed out at
  // 2 rad/s: the damper allows κ_q (upper − q) = 10 · 0.01 = 0.1 rad/s.
  q(1) = sc.model.upper(1) - 0.01;
  ref << 0.0, 2.0, 0.0, 0.0;
  r = filter.apply(sc.model, q, ref, sc.h);
  CHECK(r.active);
  CHECK(r.qdot(1) <= 0.1);
  CHECK(q(1) + sc.h * r.qdot(1) <= sc.model.upper(1));
  // Outside the limit: pushed back, at most at the speed limit.
  q(1) = sc.model.upper(1) + 0.5;
  ref.setZero();
  r = filter.apply(sc.model, q, ref, sc.h);
  CHECK(r.joints_outside_limits == 1);
  CHECK(r.qdot(1) < 0.0);
  CHECK(r.qdot(1) >= -3.0);
  // The margins of the output are non-negative, those of an offending command not.
  q = sc.q0;
  ref << 6.0, 0.0, 0.0, 0.0;
  r = filter.apply(sc.model, q, ref, sc.h);
  CHECK(filter.margins(sc.model, r.qdot).speed >= 0.0);
  CHECK(filter.margins(sc.model, ref).speed == doctest::Approx(-3.0));
  CHECK(filter.margins(sc.model, ref).speed_joint == 0);
}

TEST_CASE("safety filter: a relaxed task reports its error, the deadline returns a feasible point") {
  using Sc = Crops9SelfCollision<double>;
  static const Sc sc;
  const ActiveState st = crops9_active_state(sc, 1);
  // Push hard into the column along the tool's own direction: the task
  // cannot hold, the constraints win.
  static FilterFor<Sc, 9> filter;  // K = N: room for every binding row
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  const Sc::JointVector push = 20.0 * st.qdot_ref;
  auto r = filter.apply(sc.model, st.q, push, sc.h);
  CHECK(r.status == Status::task_relaxed);
  CHECK(!is_error(r.status));
  CHECK(r.task_error > 0.0);
  CHECK(r.task_error == doctest::Approx((st.J * r.qdot - st.J * push).norm()).epsilon(1e-9));
  auto m = filter.margins(sc.model, r.qdot);
  CHECK(m.distance >= -1e-12);
  CHECK(m.speed >= 0.0);
  CHECK(m.position >= 0.0);
  MESSAGE("crops9, 20× the min-norm velocity into the column: task_relaxed, |J q̇ − v| = "
          << r.task_error << " (|v| = " << (st.J * push).norm() << "), " << r.active_constraints
          << " binding rows, " << r.iterations << " iterations");
  // One iteration is not enough: deadline with a feasible point, no NaN.
  auto opt = filter_options<Sc>(kSafety, kInfluence);
  opt.max_iterations = 1;
  REQUIRE(filter.init(sc.collision, opt) == Status::ok);
  r = filter.apply(sc.model, st.q, push, sc.h);
  CHECK(r.status == Status::deadline);
  CHECK(all_finite(r.qdot));
  m = filter.margins(sc.model, r.qdot);
  CHECK(m.distance >= -1e-12);
  CHECK(m.damper >= -1e-12);
  CHECK(m.speed >= 0.0);
  CHECK(m.position >= 0.0);
}

TEST_CASE("safety filter: NaN/Inf and bad arguments give a Status, q̇ = 0 and keep the last valid output") {
  using Sc = Crops9SelfCollision<double>;
  static const Sc sc;
  static FilterFor<Sc> filter;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Sc::JointVector q = sc.q0, ref = Sc::JointVector::Constant(0.1);
  CHECK(filter.apply(sc.model, q, ref, sc.h).status == Status::not_initialized);
  auto bad = filter_options<Sc>(kSafety, kInfluence);
  bad.influence_distance = bad.safety_distance;
  CHECK(filter.init(sc.collision, bad) == Status::bad_argument);
  bad = filter_options<Sc>(kSafety, nan);
  CHECK(filter.init(sc.collision, bad) == Status::not_finite_input);
  bad = filter_options<Sc>(kSafety, kInfluence);
  bad.w_inv(3) = 0.0;
  CHECK(filter.init(sc.collision, bad) == Status::bad_argument);
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  const auto good = filter.apply(sc.model, q, ref, sc.h);
  REQUIRE(good.status == Status::ok);
  auto expect_error = [&](const Sc::JointVector& qq, const Sc::JointVector& rr, double dt, Status want) {
    const auto r = filter.apply(sc.model, qq, rr, dt);
    CHECK(r.status == want);
    CHECK(r.qdot == Sc::JointVector::Zero());
    CHECK(filter.last_valid().qdot == good.qdot);
    CHECK(filter.last_valid().status == Status::ok);
  };
  Sc::JointVector qn = q;
  qn(4) = nan;
  expect_error(qn, ref, sc.h, Status::not_finite_input);
  Sc::JointVector rn = ref;
  rn(2) = inf;
  expect_error(q, rn, sc.h, Status::not_finite_input);
  expect_error(q, ref, nan, Status::not_finite_input);
  expect_error(q, ref, 0.0, Status::bad_argument);
  expect_error(q, ref, -0.01, Status::bad_argument);
  // The QP alone: NaN in a constraint row.
  SafetyConstraints<double, 4, 2> cons;
  static SafetyQpWorkspace<double, 4, 2, 2, 6> ws;
  Eigen::Matrix<double, 4, 1> a = Eigen::Matrix<double, 4, 1>::Ones(),
                              x = Eigen::Matrix<double, 4, 1>::Ones();
  a(1) = nan;
  REQUIRE(cons.add(a, -1.0, 0));
  const Eigen::Matrix<double, 2, 4> J = Eigen::Matrix<double, 2, 4>::Ones();
  const auto qp =
      solve_safety_qp(ws, cons, J, (J * x).eval(), x, Eigen::Matrix<double, 4, 1>::Ones().eval(), 10);
  CHECK(qp.status == Status::not_finite_input);
  CHECK(to_string(Status::task_relaxed) == std::string("task_relaxed"));
  CHECK(!is_error(Status::task_relaxed));
}

TEST_CASE("safety filter: no heap allocation (passthrough, active, relaxed)" *
          doctest::skip(!predik::test::alloc_counting_active())) {
  using Sc = Crops9SelfCollision<double>;
  static const Sc sc;
  const ActiveState st = crops9_active_state(sc, 1);
  static FilterFor<Sc, 9> filter;
  REQUIRE(filter.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  SafetyResult<double, 9> r;
  PREDIK_CHECK_NO_ALLOC(r = filter.apply(sc.model, sc.q0, Sc::JointVector::Zero(), sc.h));
  CHECK(!r.active);
  PREDIK_CHECK_NO_ALLOC(r = filter.apply(sc.model, st.q, st.qdot_ref, sc.h));
  CHECK(r.active);
  const Sc::JointVector push = 20.0 * st.qdot_ref;
  PREDIK_CHECK_NO_ALLOC(r = filter.apply(sc.model, st.q, push, sc.h));
  CHECK(r.status == Status::task_relaxed);
  LocalIkData<double, 9, Sc::Task> data;
  Sc::JointVector qn, qd;
  Status s = Status::not_initialized;
  PREDIK_CHECK_NO_ALLOC(s = local_ik_step<Sc::Task>(sc.model, data, sc.path.sample(1.0), st.q, sc.h,
                                                    sc.params, sc.cost, filter, qn, qd));
  CHECK(!is_error(s));
}

TEST_CASE("safety filter: float and Q12_20 next to double on crops9 states") {
  using Sc = Crops9SelfCollision<double>;
  using Scf = Crops9SelfCollision<float>;
  using Qf = fixed::Q12_20;
  using Scq = Crops9SelfCollision<Qf>;
  static const Sc sc;
  static const Scf scf;
  static const Scq scq;
  static FilterFor<Sc> fd;
  static FilterFor<Scf> ff;
  static FilterFor<Scq> fq;
  REQUIRE(fd.init(sc.collision, filter_options<Sc>(kSafety, kInfluence)) == Status::ok);
  SafetyOptions<float, 9> of;
  of.safety_distance = static_cast<float>(kSafety);
  of.influence_distance = static_cast<float>(kInfluence);
  REQUIRE(ff.init(scf.collision, of) == Status::ok);
  SafetyOptions<Qf, 9> oq;
  oq.safety_distance = Qf(kSafety);
  oq.influence_distance = Qf(kInfluence);
  REQUIRE(fq.init(scq.collision, oq) == Status::ok);
  // The states of the filtered min-norm run where the filter acts (and a
  // few where it does not); the double run drives.
  LocalIkData<double, 9, Sc::Task> data;
  auto params = sc.params;
  params.alpha = 0.0;
  Sc::JointVector q = sc.q0, qd;
  double err_f = 0, err_q = 0, scale = 0;
  int compared = 0, active = 0, status_mismatch_f = 0, status_mismatch_q = 0, flagged = 0;
  for (int k = 0; k < sc.steps; ++k) {
    REQUIRE(!is_error(
        local_ik_velocity<Sc::Task>(sc.model, data, sc.path.sample(sc.h * k), q, params, NoCost{}, qd)));
    const auto rd = fd.apply(sc.model, q, qd, sc.h);
    REQUIRE(!is_error(rd.status));
    if (rd.active || k % 25 == 0) {
      const auto rf = ff.apply(scf.model, q.cast<float>().eval(), qd.cast<float>().eval(), scf.h);
      Eigen::Matrix<Qf, 9, 1> qq, qdq;
      for (int i = 0; i < 9; ++i) {
        qq(i) = Qf(q(i));
        qdq(i) = Qf(qd(i));
      }
      fixed::clear_flags();
      const auto rq = fq.apply(scq.model, qq, qdq, scq.h);
      flagged += fixed::flags() != 0;
      Eigen::Matrix<double, 9, 1> xq;
      for (int i = 0; i < 9; ++i) xq(i) = static_cast<double>(rq.qdot(i));
      status_mismatch_f += rf.status != rd.status;
      status_mismatch_q += rq.status != rd.status;
      err_f = std::max(err_f, (rf.qdot.cast<double>() - rd.qdot).cwiseAbs().maxCoeff());
      err_q = std::max(err_q, (xq - rd.qdot).cwiseAbs().maxCoeff());
      scale = std::max(scale, rd.qdot.cwiseAbs().maxCoeff());
      ++compared;
      active += rd.active;
    }
    q += sc.h * rd.qdot;
  }
  MESSAGE("crops9 filter, " << compared << " states (" << active << " active): max |q̇_float − q̇_double| = "
                            << err_f << ", max |q̇_Q12_20 − q̇_double| = " << err_q << " rad/s (largest |q̇| "
                            << scale << "); status differs float " << status_mismatch_f << ", Q12_20 "
                            << status_mismatch_q << "; Q flags raised " << flagged);
  CHECK(active > 50);
  CHECK(err_f < 1e-2);
  CHECK(err_q < 5e-2);
  CHECK(flagged == 0);
}
