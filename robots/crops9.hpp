// robots/crops9.hpp — a CROPS-like 9-DOF agricultural manipulator
// (1 prismatic lift + 8 revolute joints; paper §I-B and §IV, Fig. 1 and 7).
//
// IMPORTANT: the paper publishes no kinematic table. These parameters are a
// REPRESENTATIVE set chosen for the reference scenario `crops9_self_collision`
// (shared scenarios.md), not the real CROPS robot's data.
//
// Chain  T = J0(q0)·F0·J1(q1)·F1·…·J8(q8)·F8 : Jk is the joint motion
// (translation along local z for k = 0, rotation about the listed axis for
// k ≥ 1) and Fk a pure translation. In predik's URDF-like convention the
// offset F_{k-1} is joint k's origin and F8 is the tool transform.
//
// | k | joint       | offset Fk (x, y, z) [m] | limits      |
// |---|-------------|-------------------------|-------------|
// | 0 | prismatic z | (0.05, 0, 0.10)         | [0, 0.6] m  |
// | 1 | revolute z  | (0, 0, 0.15)            | ±2.8        |
// | 2 | revolute y  | (0.25, 0, 0)            | ±2.0        |
// | 3 | revolute y  | (0.20, 0, 0.05)         | ±2.0        |
// | 4 | revolute z  | (0.15, 0, 0)            | ±2.8        |
// | 5 | revolute y  | (0.15, 0, 0)            | ±2.0        |
// | 6 | revolute z  | (0.10, 0, 0.05)         | ±2.8        |
// | 7 | revolute y  | (0.10, 0, 0)            | ±2.0        |
// | 8 | revolute z  | (0, 0, 0.08)            | ±2.8        |
//
// At q = 0 the tool is at (1.00, 0, 0.43) with identity rotation. Task: the
// full 6-D pose of the tool frame (m = 6, redundancy 3).
#pragma once

#include <array>

#include "predik/chain.hpp"

namespace predik {
namespace robots {

constexpr int crops9_dof = 9;

/// Offsets Fk of the table above (k = 0..8).
constexpr std::array<std::array<double, 3>, crops9_dof> crops9_offsets{{
    {{0.05, 0.0, 0.10}},
    {{0.0, 0.0, 0.15}},
    {{0.25, 0.0, 0.0}},
    {{0.20, 0.0, 0.05}},
    {{0.15, 0.0, 0.0}},
    {{0.15, 0.0, 0.0}},
    {{0.10, 0.0, 0.05}},
    {{0.10, 0.0, 0.0}},
    {{0.0, 0.0, 0.08}},
}};

/// Joint axes (0 = x, 1 = y, 2 = z) and limits of the table above.
constexpr std::array<int, crops9_dof> crops9_axes{{2, 2, 1, 1, 2, 1, 2, 1, 2}};
constexpr std::array<double, crops9_dof> crops9_lower{{0.0, -2.8, -2.0, -2.0, -2.8, -2.0, -2.8, -2.0, -2.8}};
constexpr std::array<double, crops9_dof> crops9_upper{{0.6, 2.8, 2.0, 2.0, 2.8, 2.0, 2.8, 2.0, 2.8}};

template <class S>
ChainModel<S, crops9_dof> crops9_model() {
  ChainModel<S, crops9_dof> m;
  auto offset = [](std::size_t k) {
    return Transform<S>::translation(cst<S>(crops9_offsets[k][0]), cst<S>(crops9_offsets[k][1]),
                                     cst<S>(crops9_offsets[k][2]));
  };
  for (std::size_t k = 0; k < crops9_dof; ++k) {
    const Transform<S> origin = k == 0 ? Transform<S>::identity() : offset(k - 1);
    const Vector3<S> axis = Vector3<S>::Unit(crops9_axes[k]);
    m.joints[k] = k == 0 ? Joint<S>::prismatic(origin, axis) : Joint<S>::revolute(origin, axis);
    const auto i = static_cast<Eigen::Index>(k);
    m.lower(i) = cst<S>(crops9_lower[k]);
    m.upper(i) = cst<S>(crops9_upper[k]);
  }
  m.tool = offset(crops9_dof - 1);
  return m;
}

/// q_A of crops9_self_collision: q(0), the arm stretched out sideways.
template <class S>
Eigen::Matrix<S, crops9_dof, 1> crops9_qA() {
  Eigen::Matrix<S, crops9_dof, 1> q;
  q << cst<S>(0.16), cst<S>(-1.48), cst<S>(0.15), cst<S>(0.33), cst<S>(0.22), cst<S>(-0.29),
      cst<S>(0.20), cst<S>(0.00), cst<S>(-0.42);
  return q;
}

/// q_B of crops9_self_collision: only used to define pose B (tool down
/// beside the lift column, below its top).
template <class S>
Eigen::Matrix<S, crops9_dof, 1> crops9_qB() {
  Eigen::Matrix<S, crops9_dof, 1> q;
  q << cst<S>(0.30), cst<S>(-1.75), cst<S>(0.18), cst<S>(1.65), cst<S>(-0.13), cst<S>(-0.12),
      cst<S>(0.71), cst<S>(-1.33), cst<S>(0.47);
  return q;
}

}  // namespace robots
}  // namespace predik
