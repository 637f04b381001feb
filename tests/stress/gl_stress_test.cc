// The GL side of the numerical stress tests: the OpenGL backend
// (relief::stimuli_gl) against the CPU renderer on the plane contract, to
// 1/255 (SPEC §7), and finite and in [0, 1], over the cases of
// stress_cases.h. The backend is not merged into this branch yet, so the
// test reports itself skipped. When it is: render every texture of
// StressTextures() with every StressParams() at every EdgeThetasDeg()
// angle (and the sweep of StressThetasDeg() for the 8-bit levels) with
// both renderers, compare pixel by pixel, and register this file with
// XVFB in tests/stress/CMakeLists.txt (the GL tests run under Xvfb with
// Mesa's llvmpipe).
#include <gtest/gtest.h>

#include "tests/stress/stress_cases.h"

namespace relief::stress {
namespace {

TEST(GlStressTest, GlAgreesWithCpuOnThePlaneContract) {
  // The cases exist already; only the GL renderer is missing.
  ASSERT_FALSE(StressTextures().empty());
  ASSERT_FALSE(StressParams().empty());
  GTEST_SKIP() << "relief::stimuli_gl is not in this branch yet "
                  "(tests/stress/gl_stress_test.cc)";
}

}  // namespace
}  // namespace relief::stress
