#include "kernels.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#endif

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>

#include "formula.h"
#include "half.h"
#include "kernels_simd.h"
#include "relief/base/check.h"

namespace relief::stimuli::internal {

Isa BestIsa() {
  static const Isa best = [] {
    Isa isa = Isa::kScalar;
#if defined(__x86_64__) && defined(__GNUC__)
    // F16C from CPUID itself: clang's __builtin_cpu_supports does not know
    // "f16c" (the AVX2 check covers the OS's support of the AVX state).
    unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
    const bool f16c =
        __get_cpuid(1, &eax, &ebx, &ecx, &edx) && (ecx & bit_F16C);
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
        f16c) {
      isa = Isa::kAvx2;
    }
    if (isa == Isa::kAvx2 && __builtin_cpu_supports("avx512f") &&
        __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vl")) {
      isa = Isa::kAvx512;
    }
#endif
    if (const char* cap = std::getenv("RELIEF_ISA")) {
      if (std::strcmp(cap, "scalar") == 0) isa = Isa::kScalar;
      if (std::strcmp(cap, "avx2") == 0) isa = std::min(isa, Isa::kAvx2);
    }
    return isa;
  }();
  return best;
}

namespace {
std::atomic<int> active_cap{int(Isa::kAvx512)};
}  // namespace

Isa ActiveIsa() {
  return Isa(
      std::min(int(BestIsa()), active_cap.load(std::memory_order_relaxed)));
}

void SetActiveIsa(Isa isa) {
  active_cap.store(int(isa), std::memory_order_relaxed);
}

const char* IsaName(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return "scalar";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
  }
  return "scalar";
}

namespace {

inline float Cosine(const KernelInput& in, size_t i) {
  return std::clamp(in.nx[i] * in.lx + in.ny[i] * in.ly + in.nz[i] * in.lz,
                    -1.0f, 1.0f);
}

// The scalar kernels, from sample `begin` to the end of the run. A sample at
// or below skip_cos is certainly 0 and is not evaluated.
void WarpScalar(const KernelTables& tb, const KernelInput& in, size_t begin,
                float* out) {
  for (size_t i = begin; i < in.count; ++i) out[i] = tb.t[in.texel[i]];
}

void DiffuseScalar(const KernelTables& tb, const KernelInput& in, size_t begin,
                   float* out) {
  for (size_t i = begin; i < in.count; ++i) {
    const float c = Cosine(in, i);
    out[i] =
        c > tb.skip_cos ? formula::ReliefDiffuse(tb.t[in.texel[i]], c) : 0.0f;
  }
}

void BlackshotScalar(const KernelTables& tb, const KernelInput& in,
                     size_t begin, float* out) {
  for (size_t i = begin; i < in.count; ++i) {
    const float c = Cosine(in, i);
    const uint32_t j = in.texel[i];
    out[i] = c > tb.skip_cos
                 ? formula::ReliefBlackshot(tb.t[j], tb.black_cos[j], c)
                 : 0.0f;
  }
}

void Shade25DScalar(const KernelTables& tb, const KernelInput& in, size_t begin,
                    float* out) {
  for (size_t i = begin; i < in.count; ++i) {
    const float c = Cosine(in, i);
    if (!(c > tb.skip_cos)) {
      out[i] = 0.0f;
      continue;
    }
    const uint32_t word = tb.ab_half[in.texel[i]];
    out[i] = formula::Relief25D(HalfToFloatFinite(word & 0xffff),
                                HalfToFloatFinite(word >> 16), c);
  }
}

}  // namespace

size_t KernelWidth(Isa isa) {
  return isa == Isa::kAvx512 ? 16 : isa == Isa::kAvx2 ? 8 : 1;
}

void ShadeRunIsa(Isa isa, Mode mode, const KernelTables& tables,
                 const KernelInput& in, float* out) {
  size_t done = 0;
  const bool wide = isa == Isa::kAvx512;
  const bool simd = isa != Isa::kScalar;
  switch (mode) {
    case Mode::kWarp:
      if (simd) {
        done = wide ? WarpRunAvx512(tables, in, out)
                    : WarpRunAvx2(tables, in, out);
      }
      WarpScalar(tables, in, done, out);
      return;
    case Mode::kDiffuse:
      if (simd) {
        done = wide ? DiffuseRunAvx512(tables, in, out)
                    : DiffuseRunAvx2(tables, in, out);
      }
      DiffuseScalar(tables, in, done, out);
      return;
    case Mode::kBlackshot:
      if (simd) {
        done = wide ? BlackshotRunAvx512(tables, in, out)
                    : BlackshotRunAvx2(tables, in, out);
      }
      BlackshotScalar(tables, in, done, out);
      return;
    case Mode::k25D:
      if (simd) {
        done = wide ? Shade25DRunAvx512(tables, in, out)
                    : Shade25DRunAvx2(tables, in, out);
      }
      Shade25DScalar(tables, in, done, out);
      return;
    case Mode::kPhysical:
      break;
  }
  RELIEF_CHECK(false, "ShadeRun: 'physical' is not a shading model");
}

void ShadeRun(Mode mode, const KernelTables& tables, const KernelInput& in,
              float* out) {
  ShadeRunIsa(ActiveIsa(), mode, tables, in, out);
}

void ColorizeRun(const float* gain, const uint32_t* texel, const float* gray,
                 size_t count, float* out) {
  for (size_t i = 0; i < count; ++i) {
    const float* g = gain + 3 * size_t(texel[i]);
    // c t'/t <= c <= 1 exactly, but the float gain times a t' rounded
    // above t (binary16 A, float t) can exceed 1 by a few ulps for
    // saturated colours: clamped.
    out[3 * i] = std::min(g[0] * gray[i], 1.0f);
    out[3 * i + 1] = std::min(g[1] * gray[i], 1.0f);
    out[3 * i + 2] = std::min(g[2] * gray[i], 1.0f);
  }
}

}  // namespace relief::stimuli::internal
