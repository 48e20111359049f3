// examples/firmware/mpc_controller.cpp — the MPC firmware's controller
// object (static storage; its sizeof is the "workspace" of the footprint
// table).
//
// A translation unit of its own so that the controller's constructor —
// run once at start-up, it only fills members with zeros, identities and
// constants — is compiled with the size-optimising flags of the support
// code (PREDIK_TARGET_COLD_FLAGS) instead of the solver's loop-unrolling
// ones, under which it grows to ~4 KB of straight-line stores.
#include "mpc_loop.hpp"

#ifndef PREDIK_FW_HORIZON
#define PREDIK_FW_HORIZON 50
#endif

namespace predik_fw {
Controller<PREDIK_FW_HORIZON> firmware_controller;
}  // namespace predik_fw
