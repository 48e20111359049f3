// predik_demo — the two reference scenarios (shared scenarios.md) with the
// instantaneous baseline of the paper, Eq. (2)–(4) with task feedback:
//
//   q̇ = J#(ẋ_d + K e) + α N (−∂L/∂q)ᵀ,   explicit Euler, h = 0.01 s, K = 10 1/s, W = I
//
//   min-norm   α = 0 (L unused): the minimum-norm solution
//   local-jl   α = 1, L = l_l, the joint-limit cost of paper Eq. (37)
//              (thresholds at centre ± 0.9 half-range, weight 1)
//
// Scenarios: planar4_obstacle's line P0 = (2.2, 1.6) → P1 = (2.2, −1.4) in
// 4 s (400 steps) from q0, and crops9_self_collision's pose path A → B (3 s
// quintic + 0.5 s hold, 350 steps) from q_A. The collision cost (Eq. 38) is
// not part of this version, so the obstacle and the lift column are not
// avoided here; the table says so.
//
// Printed per run: peak and mean pseudoenergy E = q̇ᵀq̇ (crops9: revolute
// joints 1–8 only, as in the paper's Fig. 7), maximum tracking error
// (position; orientation as the angle of R_dᵀR), steps that ended outside
// the joint limits, the largest joint-limit cost l_l met on the run (0 = no
// joint entered its band, so the cost cannot act), and the median wall time
// of one local_ik_step.
//
// Exit code: 0 when every step returned ok, singular or
// joint_limit_violation (the latter is a reported result of the baseline,
// not a failure of the program); 1 on any other error status.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <Eigen/Core>

#include "crops9.hpp"
#include "planar4.hpp"
#include "predik/chain.hpp"
#include "predik/config.hpp"
#include "predik/costs.hpp"
#include "predik/local_ik.hpp"
#include "predik/task.hpp"

namespace {

/// Figures of one run.
struct Row {
  const char* scenario;
  const char* law;
  double peak_energy = 0.0;
  double mean_energy = 0.0;
  double max_position_error = 0.0;     // [m]
  double max_orientation_error = 0.0;  // [rad], pose tasks only
  int limit_violations = 0;            // steps whose q_next left [lower, upper]
  int singular_steps = 0;
  double max_limit_cost = 0.0;         // max of the joint-limit cost l_l(q) over the run (both laws)
  double median_step_us = 0.0;
  predik::Status status = predik::Status::ok;  // first error, else ok
};

/// Integrates the local law over `steps` steps from q0 and measures every
/// node. `revolute_from` is the first joint counted in E (crops9: 1);
/// `limits` is evaluated on every node of both laws (how far into the
/// joint-limit bands the run goes, whether or not the law uses the cost).
template <class Task, int N, int K, class Cost>
Row run(const char* scenario, const char* law, const predik::ChainModel<double, N>& model,
        const predik::PosePath<double, K>& path, Eigen::Matrix<double, N, 1> q, int steps, double h,
        const predik::IkParams<double, N>& params, const Cost& cost,
        const predik::JointLimitCost<double, N>& limits, int revolute_from) {
  Row row{scenario, law};
  predik::LocalIkData<double, N, Task> data;
  Eigen::Matrix<double, N, 1> q_next, qdot;
  std::vector<double> step_us;
  step_us.reserve(static_cast<std::size_t>(steps));
  double energy_sum = 0.0;

  const auto measure_tracking = [&](const Eigen::Matrix<double, N, 1>& qk, double t) {
    predik::ChainData<double, N> fk;
    predik::forward_kinematics(model, fk, qk);
    const predik::PathSample<double> ref = path.sample(t);
    constexpr int P = Task::dim < 3 ? Task::dim : 3;
    const double ep = (ref.p - fk.tool.p).template head<P>().norm();
    row.max_position_error = std::max(row.max_position_error, ep);
    if constexpr (Task::dim == 6) {
      const Eigen::Matrix3d dR = ref.R.transpose() * fk.tool.R;
      row.max_orientation_error = std::max(row.max_orientation_error, predik::so3_log(dR).norm());
    }
  };

  for (int k = 0; k < steps; ++k) {
    const double t = k * h;
    const predik::PathSample<double> ref = path.sample(t);
    const auto t0 = std::chrono::steady_clock::now();
    const predik::Status st = predik::local_ik_step<Task>(model, data, ref, q, h, params, cost, q_next, qdot);
    const auto t1 = std::chrono::steady_clock::now();
    step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (predik::is_error(st) && st != predik::Status::joint_limit_violation) {
      row.status = st;
      return row;
    }
    if (st == predik::Status::joint_limit_violation) ++row.limit_violations;
    if (st == predik::Status::singular) ++row.singular_steps;
    Eigen::Matrix<double, N, 1> unused_gradient = Eigen::Matrix<double, N, 1>::Zero();
    row.max_limit_cost = std::max(row.max_limit_cost, limits.add(q, unused_gradient));
    measure_tracking(q, t);
    const double e = qdot.tail(N - revolute_from).squaredNorm();
    row.peak_energy = std::max(row.peak_energy, e);
    energy_sum += e;
    q = q_next;
  }
  measure_tracking(q, steps * h);
  row.mean_energy = energy_sum / steps;
  std::nth_element(step_us.begin(), step_us.begin() + steps / 2, step_us.end());
  row.median_step_us = step_us[static_cast<std::size_t>(steps / 2)];
  return row;
}

void print_row(const Row& r) {
  char ori[32];
  if (r.max_orientation_error > 0.0)
    std::snprintf(ori, sizeof ori, "%10.2e", r.max_orientation_error);
  else
    std::snprintf(ori, sizeof ori, "%10s", "-");
  std::printf("%-22s %-9s %9.4f %9.4f %10.2e %s %7d %5d %9.3g %8.2f  %s\n", r.scenario, r.law, r.peak_energy,
              r.mean_energy, r.max_position_error, ori, r.limit_violations, r.singular_steps, r.max_limit_cost,
              r.median_step_us, predik::to_string(r.status));
}

}  // namespace

int main() {
  const double h = 0.01;
  std::vector<Row> rows;

  // --- planar4_obstacle: the line, without the obstacle ----------------------------
  {
    const auto model = predik::robots::planar4_model<double>();
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    auto path = predik::make_line_path(Eigen::Vector3d(2.2, 1.6, 0.0), I, Eigen::Vector3d(2.2, -1.4, 0.0), I, 4.0);
    if (path.finalize() != predik::Status::ok) return 1;
    using Task = predik::PositionTask<double, 2>;
    predik::IkParams<double, 4> min_norm;
    min_norm.alpha = 0.0;
    predik::IkParams<double, 4> local;
    local.alpha = 1.0;
    const auto jl = predik::JointLimitCost<double, 4>::from_limits(model, 0.9);
    const auto q0 = predik::robots::planar4_q0<double>();
    rows.push_back(run<Task>("planar4_obstacle", "min-norm", model, path, q0, 400, h, min_norm,
                             predik::NoCost{}, jl, 0));
    rows.push_back(run<Task>("planar4_obstacle", "local-jl", model, path, q0, 400, h, local, jl, jl, 0));
  }

  // --- crops9_self_collision: pose path A → B, 3 s + 0.5 s hold --------------------
  std::size_t crops9_workspace = 0;
  {
    const auto model = predik::robots::crops9_model<double>();
    const auto qA = predik::robots::crops9_qA<double>();
    predik::ChainData<double, 9> fkA, fkB;
    if (predik::forward_kinematics(model, fkA, qA) != predik::Status::ok ||
        predik::forward_kinematics(model, fkB, predik::robots::crops9_qB<double>()) != predik::Status::ok)
      return 1;
    auto path = predik::make_line_path(fkA.tool.p, fkA.tool.R, fkB.tool.p, fkB.tool.R, 3.0);
    if (path.finalize() != predik::Status::ok) return 1;
    using Task = predik::PoseTask<double>;
    crops9_workspace = sizeof(predik::LocalIkData<double, 9, Task>);
    predik::IkParams<double, 9> min_norm;
    min_norm.alpha = 0.0;
    predik::IkParams<double, 9> local;
    local.alpha = 1.0;
    const auto jl = predik::JointLimitCost<double, 9>::from_limits(model, 0.9);
    rows.push_back(run<Task>("crops9_self_collision", "min-norm", model, path, qA, 350, h, min_norm,
                             predik::NoCost{}, jl, 1));
    rows.push_back(run<Task>("crops9_self_collision", "local-jl", model, path, qA, 350, h, local, jl, jl, 1));
  }

  std::printf("predik_demo: local inverse kinematics (paper Eq. 2-4), h = %.2f s, K = 10 1/s, W = I\n", h);
  std::printf("note: no collision model yet - the obstacle (planar4) and the lift column (crops9) are not avoided\n");
  std::printf("%-22s %-9s %9s %9s %10s %10s %7s %5s %9s %8s  %s\n", "scenario", "law", "peak_E", "mean_E",
              "max_pos_m", "max_ori_r", "limviol", "sing", "max_l_l", "step_us", "status");
  bool ok = true;
  for (const Row& r : rows) {
    print_row(r);
    ok = ok && !(predik::is_error(r.status) && r.status != predik::Status::joint_limit_violation);
  }
  std::printf("E = qdot^T qdot (crops9: revolute joints 1-8); max_l_l = largest joint-limit cost (Eq. 37) on "
              "the run (0: no joint entered its 0.9 band, so local-jl equals min-norm); step_us = median wall time of "
              "one local_ik_step\n");
  std::printf("workspace LocalIkData<double, 9, PoseTask> = %zu bytes\n", crops9_workspace);
  return ok ? 0 : 1;
}
