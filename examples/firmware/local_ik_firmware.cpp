// examples/firmware/local_ik_firmware.cpp — the local IK baseline only
// (paper Eq. 2–4 with task feedback), the smallest predik program: every
// core, including the FPU-less Cortex-M0+/M3 (float in software there).
//
// crops9_self_collision (robots/scenarios.hpp) in float: 6-D pose task,
// nullspace term −α ∂L/∂q with L = l_c + l_l (30 self-collision pairs,
// joint limits), explicit Euler with h = 10 ms over the 350 steps of the
// scenario, over simulated joints (position = last setpoint). Checks per
// step, as the MPC firmware (mpc_loop.hpp): Status (joint_limit_violation
// is a failure here), finite q̇, no collision, |e| ≤ 1e-3, joint speed ≤
// 2 rad/s; exit status = Failure code (0 = pass).
//
// Arguments: cycles=<n> (default 350), quiet (no setpoint lines).
// Instruction counts (tools/qemu_insn_plugin): every local_ik_step is one
// begin/end interval ("measure local_ik_step <n>").
#include "board_support.hpp"
#include "fw_io.hpp"
#include "insn_markers.h"
#include "mpc_loop.hpp"  // Scenario, Failure, S (the loop itself is not used)

#ifndef PREDIK_FW_TARGET
#define PREDIK_FW_TARGET "host"
#endif
#ifndef PREDIK_FW_CONFIG
#define PREDIK_FW_CONFIG "local_ik"
#endif

namespace {

using namespace predik_fw;
using Data = predik::LocalIkData<S, dof, Scenario::Task>;

Data data;  // the whole RAM of the local IK ("workspace" of the footprint table)

bool starts_with(const char* s, const char* prefix) {
  while (*prefix != '\0')
    if (*s++ != *prefix++) return false;
  return true;
}

int parse_int(const char* s, int fallback) {
  int v = 0;
  if (*s < '0' || *s > '9') return fallback;
  while (*s >= '0' && *s <= '9') v = v * 10 + (*s++ - '0');
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  using predik::Status;
  int cycles = 350;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    if (starts_with(argv[i], "cycles=")) cycles = parse_int(argv[i] + 7, cycles);
    else if (starts_with(argv[i], "quiet")) quiet = true;
  }
  const S max_task_error = 1e-3f;
  const S max_joint_speed = 2.0f;

  static const Scenario sc;
  Failure failure = sc.status == Status::ok ? Failure::none : Failure::init;
  int failed_cycle = -1;
  Status last = Status::ok;
  S worst_error = 0.0f, min_distance = 1e30f, max_speed = 0.0f;
  JointVector q = sc.q0;
  JointVector q_next = q, qdot = JointVector::Zero();
  predik::ChainData<S, dof> fk;
  Scenario::CData cdata;
  int k = 0;
  out_measure("local_ik_step", cycles);
  for (; k < cycles && failure == Failure::none; ++k) {
    const S t = sc.h * static_cast<S>(k);
    const predik::PathSample<S> ref = sc.path.sample(t);
    predik_insn_begin();
    last = predik::local_ik_step<Scenario::Task>(sc.model, data, ref, q, sc.h, sc.params, sc.cost, q_next, qdot);
    predik_insn_end();
    const S speed = qdot.cwiseAbs().maxCoeff();
    if (last == Status::joint_limit_violation) failure = Failure::joint_limit;
    else if (predik::is_error(last)) failure = Failure::status;
    else if (!predik::all_finite(q_next) || !predik::all_finite(qdot)) failure = Failure::not_finite;
    else if (predik::forward_kinematics(sc.model, fk, q_next) != Status::ok ||
             predik::collision_distances(sc.collision, sc.model, fk, cdata) != Status::ok ||
             predik::collision_status(cdata) != Status::ok)
      failure = Failure::collision;
    else if (!(data.error.norm() <= max_task_error)) failure = Failure::tracking;
    else if (!(speed <= max_joint_speed)) failure = Failure::speed;
    if (failure != Failure::none) {
      failed_cycle = k;
      break;
    }
    worst_error = predik::max_of(worst_error, data.error.norm());
    min_distance = predik::min_of(min_distance, cdata.min_distance);
    max_speed = predik::max_of(max_speed, speed);
    if (!quiet) out_setpoint(k, q_next.data(), dof, 0, 0);
    q = q_next;
  }

  out_summary_begin("local_ik_firmware");
  out_field("target", PREDIK_FW_TARGET);
  out_field("config", PREDIK_FW_CONFIG);
  out_field("cycles", static_cast<long>(failed_cycle < 0 ? k : failed_cycle));
  out_field("status", predik::to_string(last));
  out_field("max_task_error", worst_error);
  out_field("min_distance", min_distance);
  out_field("max_speed", max_speed);
  out_field("workspace", static_cast<long>(sizeof(Data)));
  out_field("stack", static_cast<long>(predik_fw::stack_high_water()));
  out_field("result", to_string(failure));
  if (failure != Failure::none) out_field("failed_cycle", static_cast<long>(failed_cycle));
  out_summary_end();
  return static_cast<int>(failure);
}
