# SPDX-License-Identifier: Apache-2.0
# predikTestSupport.cmake — targets shared by tests/ and tests/bench/.
#
#   predik_test_support   OBJECT library: tests/support/doctest_main.cpp +
#                         tests/support/alloc_guard.cpp (one doctest main and
#                         the counting allocator for every test executable;
#                         DOCTEST_CONFIG_SUPER_FAST_ASSERTS, see below)
#   predik_bench_support  OBJECT library: tests/support/alloc_guard.cpp only
#                         (benchmarks have their own main)
#   predik_dev            INTERFACE: what all test and bench code gets —
#                         predik::predik, the warnings, the optional peers
#                         (PREDIK_HAVE_KDL / PREDIK_HAVE_FCL), tests/ on the
#                         include path ("support/alloc_guard.hpp") and
#                         EIGEN_RUNTIME_NO_MALLOC.
#
# EIGEN_RUNTIME_NO_MALLOC is a usage requirement of these targets (not a
# per-executable flag) because Eigen's malloc switch lives in an inline
# function: every translation unit of an executable must agree on it.

include_guard(GLOBAL)

set(_predik_tests_dir "${PROJECT_SOURCE_DIR}/tests")

add_library(predik_dev INTERFACE)
target_link_libraries(predik_dev INTERFACE predik::predik predik_warnings)
if(TARGET predik_peers)
  target_link_libraries(predik_dev INTERFACE predik_peers)
else()
  target_compile_definitions(predik_dev INTERFACE PREDIK_HAVE_KDL=0 PREDIK_HAVE_FCL=0)
endif()
target_include_directories(predik_dev INTERFACE "${_predik_tests_dir}")
target_compile_definitions(predik_dev INTERFACE EIGEN_RUNTIME_NO_MALLOC)

add_library(predik_bench_support OBJECT "${_predik_tests_dir}/support/alloc_guard.cpp")
target_link_libraries(predik_bench_support PUBLIC predik_dev)

find_package(doctest CONFIG QUIET)
if(doctest_FOUND)
  add_library(predik_test_support OBJECT
    "${_predik_tests_dir}/support/doctest_main.cpp"
    "${_predik_tests_dir}/support/alloc_guard.cpp")
  target_link_libraries(predik_test_support PUBLIC predik_dev doctest::doctest)
  # Every CHECK/REQUIRE compiles to one call of doctest's assertion function
  # instead of an inline try/catch block (doctest's documented
  # DOCTEST_CONFIG_SUPER_FAST_ASSERTS): the host build spends about a fifth
  # less compiler time (564 s -> 446 s over all translation units, clang++
  # -O2). A failing assertion fails as before and REQUIRE still ends its
  # test case; what changes: an exception thrown while an assertion's
  # expression is evaluated ends the test case (reported as an unexpected
  # exception, a failure) instead of failing only that assertion, and a
  # debugger stops one frame below the failing line. A usage requirement, as
  # every translation unit of a test program must agree on it.
  target_compile_definitions(predik_test_support PUBLIC DOCTEST_CONFIG_SUPER_FAST_ASSERTS)
endif()
