// tests/compile/instantiate_float.cpp — the whole library instantiated with
// Scalar = float, the configuration that runs on Cortex-M4F/M7.
//
// Built on the host and by the cortex-m4f preset (arm-none-eabi-g++,
// -fno-exceptions -fno-rtti -DNDEBUG -DEIGEN_NO_MALLOC, -Werror, and
// -Wdouble-promotion on the cross build). It is compiled, never run: what it
// proves is that every template below instantiates in float without
// warnings, without exceptions/RTTI and without Eigen heap allocation
// (EIGEN_NO_MALLOC turns any into a compile-time-visible error path).
//
// How to extend: one section per header, in dependency order. Each section
// is guarded by __has_include so the file compiles whatever exists; inside,
// add a function with external linkage (`extern "C"` keeps the names
// readable in `arm-none-eabi-nm` / the map file) that calls the module's
// entry points with float arguments. Prefer calling real entry points over
// explicit instantiation of whole class templates: it checks exactly what a
// firmware build would use.

// --- config.hpp ---------------------------------------------------------------
#include "predik/config.hpp"

extern "C" int predik_float_config(float x, float lo, float hi) {
  const float c = predik::clamp(x, lo, hi);
  const float s = predik::square(c) + predik::cst<float>(0.5);
  const predik::Vector3<float> v = predik::Vector3<float>::Constant(s);
  const bool finite = predik::is_finite(s) && predik::all_finite(v);
  const predik::Status st = finite ? predik::Status::ok : predik::Status::not_finite_input;
  const char* name = predik::to_string(st);
  return (predik::is_ok(st) && !predik::is_error(st) && name[0] == 'o')
             ? static_cast<int>(predik::max_of(c, predik::min_of(lo, hi)))
             : -1;
}

// --- chain.hpp ------------------------------------------------------------------
// --- robots: planar4.hpp, crops9.hpp, panda.hpp --------------------------------
#if __has_include("predik/chain.hpp")
#include "predik/chain.hpp"

namespace {
template <class Model>
predik::Status chain_fk_and_jacobian(const Model& model, const float* q_in, float* J_out) {
  using S = typename Model::Scalar;
  constexpr int N = Model::dof;
  predik::ChainData<S, N> data;
  typename Model::JointVector q;
  for (int i = 0; i < N; ++i) q(i) = q_in[i];
  const predik::Status st = predik::forward_kinematics(model, data, q);
  if (!predik::is_ok(st)) return st;
  predik::ToolJacobian<S, N> J = predik::ToolJacobian<S, N>::Zero();
  predik::tool_jacobian(model, data, J);
  for (int i = 0; i < 6 * N; ++i) J_out[i] = J(i);
  return predik::check_joint_limits(model, q);
}
}  // namespace

#if __has_include("planar4.hpp")
#include "planar4.hpp"
extern "C" int predik_float_planar4_fk(const float* q, float* J) {
  static const auto model = predik::robots::planar4_model<float>();
  return static_cast<int>(chain_fk_and_jacobian(model, q, J));
}
#endif

#if __has_include("crops9.hpp")
#include "crops9.hpp"
extern "C" int predik_float_crops9_fk(const float* q, float* J) {
  static const auto model = predik::robots::crops9_model<float>();
  return static_cast<int>(chain_fk_and_jacobian(model, q, J));
}
#endif

#if __has_include("panda.hpp")
#include "panda.hpp"
extern "C" int predik_float_panda_fk(const float* q, float* J) {
  static const auto model = predik::robots::panda_model<float>();
  return static_cast<int>(chain_fk_and_jacobian(model, q, J));
}
#endif
#endif  // chain.hpp

// --- pseudoinverse.hpp ------------------------------------------------------------
#if __has_include("predik/pseudoinverse.hpp")
#include "predik/pseudoinverse.hpp"
// float instantiations of pseudoinverse.hpp go here.
#endif

// --- capsule.hpp --------------------------------------------------------------------
#if __has_include("predik/capsule.hpp")
#include "predik/capsule.hpp"
// float instantiations of capsule.hpp go here.
#endif

// --- self_collision.hpp -------------------------------------------------------------
#if __has_include("predik/self_collision.hpp")
#include "predik/self_collision.hpp"
// float instantiations of self_collision.hpp go here.
#endif

// --- costs.hpp ----------------------------------------------------------------------
#if __has_include("predik/costs.hpp")
#include "predik/costs.hpp"
// float instantiations of costs.hpp go here.
#endif

// --- task.hpp -----------------------------------------------------------------------
#if __has_include("predik/task.hpp")
#include "predik/task.hpp"
// float instantiations of task.hpp go here.
#endif

// --- local_ik.hpp -------------------------------------------------------------------
#if __has_include("predik/local_ik.hpp")
#include "predik/local_ik.hpp"
// float instantiations of local_ik.hpp go here.
#endif

// --- horizon.hpp --------------------------------------------------------------------
#if __has_include("predik/horizon.hpp")
#include "predik/horizon.hpp"
// float instantiations of horizon.hpp go here.
#endif

// --- cg.hpp -------------------------------------------------------------------------
#if __has_include("predik/cg.hpp")
#include "predik/cg.hpp"
// float instantiations of cg.hpp go here.
#endif

// --- mpc.hpp ------------------------------------------------------------------------
#if __has_include("predik/mpc.hpp")
#include "predik/mpc.hpp"
// float instantiations of mpc.hpp go here.
#endif
