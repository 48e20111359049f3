// Host vs target: the MPC control loop of the firmware
// (examples/firmware/mpc_loop.hpp: crops9, acceleration level, float,
// N = 50, h = 10 ms, 150 cycles) run here on the host and, at test time,
// as firmware under QEMU (Cortex-M4F on mps2-an386, Cortex-M7 on
// mps2-an500). The firmware prints every setpoint as IEEE-754 bit patterns;
// both runs must agree to kTolerance on every joint of every cycle.
//
// The firmware ELFs are cross-built by this build (cmake/
// predikFirmwareEquivalence.cmake: nested projects, so they are never stale)
// and run through tools/qemu-run. Without arm-none-eabi-g++ or
// qemu-system-arm the build defines PREDIK_FIRMWARE_RUNS=0 and the cases are
// reported as skipped.
//
// Why not bit-identical: the host's float code is the same source but not
// the same arithmetic — glibc's sinf/cosf vs newlib's, SSE-vectorised Eigen
// reductions (other summation order) vs scalar VFP code, different inlining
// decisions. The first cycles agree to a few float ulps (kEarlyTolerance).
// Then, on some cycle, the float line search finds a decrease on one
// platform and none on the other (the CG iteration counts over the 150
// cycles differ by one or two), the plans differ by one CG step and the
// setpoints drift apart by ~1e-4 rad, bounded by the task feedback:
// kTolerance = 5e-4 rad (0.5 mm at 1 m) leaves a margin of ~5 over what
// was measured (1.1e-4, README "On the target").
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "../examples/firmware/mpc_loop.hpp"

#ifndef PREDIK_FIRMWARE_RUNS
#define PREDIK_FIRMWARE_RUNS 0
#endif

namespace {

using predik_fw::dof;
using Setpoint = std::array<float, static_cast<std::size_t>(dof)>;

constexpr int kHorizon = 50;  // the firmware's mpc_n50_printf
constexpr double kTolerance = 5e-4;  // rad (m for the lift), per joint and cycle
// The first cycles agree to float rounding (the same code path on both
// sides); the differences grow only once a line search accepts a step on
// one platform and finds no decrease on the other.
constexpr int kEarlyCycles = 10;
constexpr double kEarlyTolerance = 1e-5;

std::vector<Setpoint> host_setpoints(predik_fw::LoopResult& result) {
  static const predik_fw::Scenario sc;
  static predik_fw::Controller<kHorizon> mpc;
  predik_fw::LoopParams params;  // the firmware's defaults
  predik_fw::NoHooks hooks;
  std::vector<Setpoint> out;
  result = predik_fw::run_loop<kHorizon>(sc, mpc, params, hooks, [&out](const predik_fw::CycleRecord& rec) {
    Setpoint s{};
    for (int i = 0; i < dof; ++i) s[static_cast<std::size_t>(i)] = rec.q(i);
    out.push_back(s);
  });
  return out;
}

struct FirmwareRun {
  std::vector<Setpoint> setpoints;
  std::string summary;
  int exit_status = -1;
};

#if PREDIK_FIRMWARE_RUNS
FirmwareRun run_firmware(const char* machine, const char* elf) {
  FirmwareRun run;
  const std::string cmd = std::string("'") + PREDIK_QEMU_RUN + "' " + machine + " '" + elf + "' 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char line[512];
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    if (std::strncmp(line, "summary ", 8) == 0) {
      run.summary = line;
      continue;
    }
    if (std::strncmp(line, "setpoint ", 9) != 0) continue;
    char* p = line + 9;
    const long cycle = std::strtol(p, &p, 10);
    if (cycle != static_cast<long>(run.setpoints.size())) break;  // out of order: reported below
    Setpoint s{};
    for (auto& v : s) {
      const auto bits = static_cast<std::uint32_t>(std::strtoul(p, &p, 16));
      std::memcpy(&v, &bits, sizeof v);
    }
    run.setpoints.push_back(s);
  }
  const int status = pclose(pipe);
  run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

void compare(const char* target, const char* machine, const char* elf) {
  predik_fw::LoopResult host_result;
  const std::vector<Setpoint> host = host_setpoints(host_result);
  REQUIRE(host_result.failure == predik_fw::Failure::none);
  const FirmwareRun fw = run_firmware(machine, elf);
  INFO("firmware " << std::string(target) << ": " << fw.summary);
  CHECK(fw.exit_status == 0);
  CHECK(fw.summary.find("result=pass") != std::string::npos);
  REQUIRE(fw.setpoints.size() == host.size());
  double max_diff = 0, max_early = 0;
  int worst_cycle = -1, first_differing = -1, identical = 0;
  for (std::size_t k = 0; k < host.size(); ++k) {
    bool same = true;
    for (std::size_t i = 0; i < host[k].size(); ++i) {
      const double d = std::abs(static_cast<double>(host[k][i]) - static_cast<double>(fw.setpoints[k][i]));
      if (d != 0) same = false;
      if (d > max_diff) {
        max_diff = d;
        worst_cycle = static_cast<int>(k);
      }
    }
    if (k < static_cast<std::size_t>(kEarlyCycles)) max_early = max_diff;
    if (same) ++identical;
    else if (first_differing < 0) first_differing = static_cast<int>(k);
  }
  MESSAGE("host vs " << std::string(target) << ": " << host.size() << " cycles, max |q_host - q_target| = " << max_diff
                     << " (cycle " << worst_cycle << "), bit-identical cycles " << identical
                     << ", first difference at cycle " << first_differing << ", first " << kEarlyCycles
                     << " cycles within " << max_early << "; tolerances " << kTolerance << ", " << kEarlyTolerance);
  CHECK(max_diff <= kTolerance);
  CHECK(max_early <= kEarlyTolerance);
}
#endif

}  // namespace

TEST_CASE("firmware: host float loop matches the Cortex-M4F firmware under QEMU" *
          doctest::skip(!PREDIK_FIRMWARE_RUNS)) {
#if PREDIK_FIRMWARE_RUNS
  compare("cortex-m4f", "mps2-an386", PREDIK_FIRMWARE_CORTEX_M4F_ELF);
#endif
}

TEST_CASE("firmware: host float loop matches the Cortex-M7 firmware under QEMU" *
          doctest::skip(!PREDIK_FIRMWARE_RUNS)) {
#if PREDIK_FIRMWARE_RUNS
  compare("cortex-m7", "mps2-an500", PREDIK_FIRMWARE_CORTEX_M7_ELF);
#endif
}

TEST_CASE("firmware: the host loop itself passes the firmware's checks") {
  predik_fw::LoopResult r;
  const std::vector<Setpoint> host = host_setpoints(r);
  CHECK(r.failure == predik_fw::Failure::none);
  CHECK(host.size() == static_cast<std::size_t>(predik_fw::LoopParams{}.cycles));
  MESSAGE("host float loop: max task error " << r.max_task_error << ", min distance " << r.min_distance
                                             << ", iterations " << r.iterations << ", rollouts " << r.rollouts);
}
