// The analytic trace of one row (geometry_simd.h) for AVX-512 (F, DQ),
// eight samples in the lanes of a double vector. Compiled with the AVX-512
// flags and -ffp-contract=off (a * b + c stays two roundings, as in the
// scalar code), only called after a runtime CPU check; it includes nothing
// whose inline functions other files share.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "geometry_simd.h"

namespace relief::stimuli::internal {

namespace {

// The constants of geometry.cc: radii, half height, and the thresholds.
constexpr double kSphereRadius = 0.9;
constexpr double kCylinderRadius = 0.8;
constexpr double kCylinderHalfHeight = 0.9;
constexpr double kTorusMajor = 0.6;
constexpr double kTorusMinor = 0.3;
constexpr double kInf = __builtin_inf();

struct V3 {
  __m512d x, y, z;
};

inline __m512d Set(double v) { return _mm512_set1_pd(v); }
inline __m512d Add(__m512d a, __m512d b) { return _mm512_add_pd(a, b); }
inline __m512d Sub(__m512d a, __m512d b) { return _mm512_sub_pd(a, b); }
inline __m512d Mul(__m512d a, __m512d b) { return _mm512_mul_pd(a, b); }
inline __m512d Div(__m512d a, __m512d b) { return _mm512_div_pd(a, b); }
// The square root (the masked form: GCC 12 warns of the plain one's
// undefined pass-through operand once it is inlined into some callers).
inline __m512d Sqrt(__m512d a) { return _mm512_mask_sqrt_pd(a, 0xff, a); }
inline __m512d Neg(__m512d a) { return _mm512_xor_pd(a, Set(-0.0)); }
inline __m512d Abs(__m512d a) { return _mm512_andnot_pd(Set(-0.0), a); }
inline __m512d Blend(__mmask8 k, __m512d a, __m512d b) {  // k ? b : a
  return _mm512_mask_blend_pd(k, a, b);
}
inline __mmask8 Gt(__m512d a, __m512d b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ);
}
inline __mmask8 Lt(__m512d a, __m512d b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_LT_OQ);
}

// glm::dot: (a.x b.x + a.y b.y) + a.z b.z.
inline __m512d Dot(const V3& a, const V3& b) {
  return Add(Add(Mul(a.x, b.x), Mul(a.y, b.y)), Mul(a.z, b.z));
}

// glm's mat3 * vec3, m column-major: m[0] v.x + m[3] v.y + m[6] v.z, ...
inline V3 MatVec(const double* m, const V3& v) {
  return {
      Add(Add(Mul(Set(m[0]), v.x), Mul(Set(m[3]), v.y)), Mul(Set(m[6]), v.z)),
      Add(Add(Mul(Set(m[1]), v.x), Mul(Set(m[4]), v.y)), Mul(Set(m[7]), v.z)),
      Add(Add(Mul(Set(m[2]), v.x), Mul(Set(m[5]), v.y)), Mul(Set(m[8]), v.z))};
}

// glm::normalize: v times 1 / sqrt(dot(v, v)).
inline V3 Normalize(const V3& v) {
  const __m512d inv = Div(Set(1.0), Sqrt(Dot(v, v)));
  return {Mul(v.x, inv), Mul(v.y, inv), Mul(v.z, inv)};
}

// o + t d.
inline V3 Along(const V3& o, __m512d t, const V3& d) {
  return {Add(o.x, Mul(t, d.x)), Add(o.y, Mul(t, d.y)), Add(o.z, Mul(t, d.z))};
}

inline V3 Blend(__mmask8 k, const V3& a, const V3& b) {
  return {Blend(k, a.x, b.x), Blend(k, a.y, b.y), Blend(k, a.z, b.z)};
}

// IntersectSphere and NearestRoot: the hit point and normal where *hit.
void Sphere(const V3& o, const V3& d, __mmask8* hit, V3* p, V3* n) {
  const double r = kSphereRadius;
  const __m512d a = Dot(d, d), b = Dot(o, d), c = Sub(Dot(o, o), Set(r * r));
  const __m512d disc = Sub(Mul(b, b), Mul(a, c));
  const __mmask8 valid =
      __mmask8(~(_mm512_cmp_pd_mask(disc, Set(0.0), _CMP_LT_OQ) |
                 _mm512_cmp_pd_mask(a, Set(0.0), _CMP_EQ_OQ)));
  const __m512d sq = Sqrt(disc);
  const __m512d q = Blend(Gt(b, Set(0.0)), Neg(Sub(b, sq)), Neg(Add(b, sq)));
  const __m512d t0 = Div(q, a);
  const __m512d t1 =
      Blend(_mm512_cmp_pd_mask(q, Set(0.0), _CMP_NEQ_UQ), t0, Div(c, q));
  const __mmask8 swap = Gt(t0, t1);
  const __m512d lo = Blend(swap, t0, t1), hi = Blend(swap, t1, t0);
  const __mmask8 lo_ok = Gt(lo, Set(1e-12)), hi_ok = Gt(hi, Set(1e-12));
  const __m512d t = Blend(lo_ok, hi, lo);
  *hit = valid & (lo_ok | hi_ok);
  *p = Along(o, t, d);
  *n = Normalize(*p);
}

// IntersectCylinder: the side's nearer root within the height, then the
// caps where nearer; the hit point and normal where *hit, *cap where a cap
// is the nearer.
void Cylinder(const V3& o, const V3& d, __mmask8* hit, V3* p, V3* n,
              __mmask8* cap) {
  const double r = kCylinderRadius, h = kCylinderHalfHeight;
  __m512d best = Set(kInf);
  const __m512d zero = Set(0.0);
  *p = {zero, zero, zero};
  *n = {zero, zero, zero};
  // Side.
  const __m512d a = Add(Mul(d.x, d.x), Mul(d.z, d.z));
  const __m512d b = Add(Mul(o.x, d.x), Mul(o.z, d.z));
  const __m512d c = Sub(Add(Mul(o.x, o.x), Mul(o.z, o.z)), Set(r * r));
  const __m512d disc = Sub(Mul(b, b), Mul(a, c));
  const __mmask8 side =
      Gt(a, zero) & _mm512_cmp_pd_mask(disc, zero, _CMP_GE_OQ);
  const __m512d sq = Sqrt(disc);
  const __m512d nb = Neg(b);
  const __m512d roots[2] = {Div(Sub(nb, sq), a), Div(Add(nb, sq), a)};
  for (const __m512d t : roots) {
    const V3 q = Along(o, t, d);
    const __mmask8 take = side & Gt(t, Set(1e-12)) & Lt(t, best) &
                          _mm512_cmp_pd_mask(Abs(q.y), Set(h), _CMP_LE_OQ);
    best = Blend(take, best, t);
    *p = Blend(take, *p, q);
    *n = Blend(take, *n, Normalize({q.x, zero, q.z}));
  }
  // Caps.
  const __mmask8 caps = Gt(Abs(d.y), Set(1e-15));
  const double signs[2] = {1.0, -1.0};
  for (const double sign : signs) {
    const __m512d t = Div(Sub(Set(sign * h), o.y), d.y);
    const V3 q = Along(o, t, d);
    const __mmask8 take = caps & Gt(t, Set(1e-12)) & Lt(t, best) &
                          _mm512_cmp_pd_mask(Add(Mul(q.x, q.x), Mul(q.z, q.z)),
                                             Set(r * r), _CMP_NGT_UQ);
    best = Blend(take, best, t);
    *p = Blend(take, *p, q);
    *n = Blend(take, *n, V3{zero, Set(sign), zero});
    *cap |= take;
  }
  *hit = Lt(best, Set(kInf));
}

// IntersectPlane: z = 0 where the ray is not parallel to it (|d.z| not
// below 1e-15) and t = -o.z / d.z > 0; the normal +z against the ray.
void Plane(const V3& o, const V3& d, __mmask8* hit, V3* p, V3* n) {
  const __m512d zero = Set(0.0);
  const __mmask8 crosses =
      _mm512_cmp_pd_mask(Abs(d.z), Set(1e-15), _CMP_NLT_UQ);
  const __m512d t = Div(Neg(o.z), d.z);
  *hit = crosses & Gt(t, zero);
  *p = Along(o, t, d);
  *n = {zero, zero, Blend(Lt(d.z, zero), Set(-1.0), Set(1.0))};
}

// TorusDistance: sqrt(q^2 + p.z^2) - r with q = sqrt(p.x^2 + p.y^2) - R.
inline __m512d TorusDistance(const V3& p) {
  const __m512d q =
      Sub(Sqrt(Add(Mul(p.x, p.x), Mul(p.y, p.y))), Set(kTorusMajor));
  return Sub(Sqrt(Add(Mul(q, q), Mul(p.z, p.z))), Set(kTorusMinor));
}

// IntersectTorus, before its loop: the normalised direction, and the lanes
// that enter the bounding sphere with t <= t_end, at t, until t_end. A NaN
// disc enters, as in the scalar code, and fails t <= t_end.
struct TorusStart {
  V3 d;
  __m512d t, t_end;
  __mmask8 enter;
};
TorusStart StartTorus(const V3& o, const V3& d_in, __mmask8 lanes) {
  TorusStart s;
  s.d = Normalize(d_in);
  constexpr double kBound = kTorusMajor + kTorusMinor + 1e-6;
  const __m512d zero = Set(0.0);
  const __m512d b = Dot(o, s.d);
  const __m512d c = Sub(Dot(o, o), Set(kBound * kBound));
  const __m512d disc = Sub(Mul(b, b), c);
  const __m512d sq = Sqrt(disc);
  const __m512d nb = Neg(b);
  const __m512d first = Sub(nb, sq);
  // std::max(first, 0.0): 0 where first < 0, else first.
  s.t = Blend(Lt(first, zero), first, zero);
  s.t_end = Add(nb, sq);
  s.enter = lanes & __mmask8(~Lt(disc, zero)) &
            _mm512_cmp_pd_mask(s.t, s.t_end, _CMP_LE_OQ);
  return s;
}

// IntersectTorus after its loop: the hit point at t and its normal, away
// from the ring.
void FinishTorus(const V3& o, const V3& d, __m512d t, V3* p, V3* n) {
  const __m512d zero = Set(0.0);
  *p = Along(o, t, d);
  const __m512d rho = Sqrt(Add(Mul(p->x, p->x), Mul(p->y, p->y)));
  const __mmask8 round = Gt(rho, zero);
  const V3 ring = {Blend(round, Set(1.0), Div(p->x, rho)),
                   Blend(round, zero, Div(p->y, rho)), zero};
  const __m512d major = Set(kTorusMajor);
  *n = Normalize({Sub(p->x, Mul(major, ring.x)), Sub(p->y, Mul(major, ring.y)),
                  Sub(p->z, Mul(major, ring.z))});
}

// FacingNormal(rot n, d): unit, facing the viewer; -d where degenerate.
V3 Facing(const double* rot, const V3& n_object, const V3& d) {
  V3 n = MatVec(rot, n_object);
  const __m512d len = Sqrt(Dot(n, n));
  const __mmask8 ok = Gt(len, Set(1e-20)) & Lt(len, Set(kInf));
  n = {Div(n.x, len), Div(n.y, len), Div(n.z, len)};
  const __mmask8 flip = Gt(Dot(n, d), Set(0.0));
  n = Blend(flip, n, V3{Neg(n.x), Neg(n.y), Neg(n.z)});
  return Blend(ok, V3{Neg(d.x), Neg(d.y), Neg(d.z)}, n);
}

// TexelMapper::WrapIndex: floor(coord) wrapped into [0, n) (clamped where
// the remainder rounds to n; a NaN's index converts to INT64_MIN, as the
// scalar conversion does, and clamps to 0).
inline __m512i WrapIndex(__m512d coord, int n) {
  const __m512d f = _mm512_roundscale_pd(coord, _MM_FROUND_TO_NEG_INF);
  const __m512d nd = Set(double(n));
  const __mmask8 inside =
      _mm512_cmp_pd_mask(f, Set(0.0), _CMP_GE_OQ) & Lt(f, nd);
  const __m512d m =
      Sub(f, Mul(nd, _mm512_roundscale_pd(Div(f, nd), _MM_FROUND_TO_NEG_INF)));
  const __m512i wrapped = _mm512_min_epi64(
      _mm512_max_epi64(_mm512_cvttpd_epi64(m), _mm512_setzero_si512()),
      _mm512_set1_epi64(n - 1));
  return _mm512_mask_blend_epi64(inside, wrapped, _mm512_cvttpd_epi64(f));
}

// The lanes of samples [x, x + 8) that lie before w.
inline __mmask8 RowLanes(int w, int x) {
  const int left = w - x;
  return left >= 8 ? 0xff : __mmask8((1u << left) - 1);
}

// TexelMapper, orthographic: x = (p.x + aspect) per_unit + ox,
// y = (1 - p.y) per_unit + oy.
inline void OrthographicTexelCoords(__m512d px, __m512d py, double aspect,
                                    double per_unit, double ox, double oy,
                                    __m512d* tx, __m512d* ty) {
  *tx = Add(Mul(Add(px, Set(aspect)), Set(per_unit)), Set(ox));
  *ty = Add(Mul(Sub(Set(1.0), py), Set(per_unit)), Set(oy));
}

// TexelMapper's texel: the wrapped row times tw plus the wrapped column;
// ~0 outside h.
inline __m256i TexelIndex(__m512d tx, __m512d ty, int tw, int th, __mmask8 h) {
  const __m512i index = _mm512_add_epi64(
      _mm512_mullo_epi64(WrapIndex(ty, th), _mm512_set1_epi64(tw)),
      WrapIndex(tx, tw));
  return _mm256_mask_blend_epi32(h, _mm256_set1_epi32(-1),
                                 _mm512_cvtepi64_epi32(index));
}

// The sample centres x + 0.5 of columns [x, x + 8).
inline __m512d SampleCentres(int x) {
  const __m256i lane = _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0);
  return Add(_mm512_cvtepi32_pd(_mm256_add_epi32(_mm256_set1_epi32(x), lane)),
             Set(0.5));
}

// RasterizeMesh's barycentric weights at the sample centres (cx, cy) of
// the triangle with corners (sx_j, sy_j), dy_j = sy_j - cy, before the
// perspective correction.
inline void EdgeWeights(__m512d sx0, __m512d sx1, __m512d sx2, __m512d dy0,
                        __m512d dy1, __m512d dy2, __m512d cx, __m512d area,
                        __m512d* b) {
  b[0] = Div(Sub(Mul(Sub(sx1, cx), dy2), Mul(Sub(sx2, cx), dy1)), area);
  b[1] = Div(Sub(Mul(Sub(sx2, cx), dy0), Mul(Sub(sx0, cx), dy2)), area);
  b[2] = Sub(Sub(Set(1.0), b[0]), b[1]);
}

// RasterizeMesh's perspective correction of the weights: each over its
// corner's depth, then over their sum.
inline void PerspectiveWeights(__m512d w0, __m512d w1, __m512d w2, __m512d* b) {
  b[0] = Div(b[0], w0);
  b[1] = Div(b[1], w1);
  b[2] = Div(b[2], w2);
  const __m512d sum = Add(Add(b[0], b[1]), b[2]);
  for (int j = 0; j < 3; ++j) b[j] = Div(b[j], sum);
}

// The ray of the samples [x, x + 8) of the row (lanes k): its origin and
// direction in object space, and its world direction.
__attribute__((always_inline)) inline void RowRays(const AnalyticRow& row,
                                                   int x, __mmask8 k, V3* o,
                                                   V3* d, V3* d_world) {
  const __m512d qx = _mm512_maskz_loadu_pd(k, row.qx + x);
  const __m512d qy = Set(row.qy);
  if (row.ortho) {
    *o = MatVec(row.inv, V3{qx, qy, Set(10.0)});
    *d = {Set(row.d_object[0]), Set(row.d_object[1]), Set(row.d_object[2])};
    *d_world = {Set(0.0), Set(0.0), Set(-1.0)};
  } else {
    const __m512d zero = Set(0.0);
    *o = MatVec(row.inv, V3{zero, zero, Set(row.distance)});
    *d_world = Normalize({qx, qy, Set(-row.distance)});
    *d = MatVec(row.inv, *d_world);
  }
}

// Samples [x, x + 8) of the row (lanes k) out: where h, the texel of the hit
// point p (with the uv mapping: the point itself, and `cap`) and the facing
// normal of n; elsewhere texel ~0.
__attribute__((always_inline)) inline void StoreSamples(
    const AnalyticRow& row, int x, __mmask8 k, __mmask8 h, __mmask8 cap,
    const V3& p, const V3& n, const V3& d_world, uint32_t* texel, float* nx,
    float* ny, float* nz) {
  const V3 f = Facing(row.rot, n, d_world);
  if (row.hit_x != nullptr) {  // the uv mapping: the caller's
    // (h may have lanes past the row's end: those of qx = 0.)
    _mm512_mask_storeu_pd(row.hit_x + x, h & k, p.x);
    _mm512_mask_storeu_pd(row.hit_y + x, h & k, p.y);
    _mm512_mask_storeu_pd(row.hit_z + x, h & k, p.z);
    _mm_mask_storeu_epi8(row.cap + x, k,
                         _mm_and_si128(_mm_movm_epi8(cap), _mm_set1_epi8(1)));
    _mm256_mask_storeu_epi32(texel + x, k,
                             _mm256_mask_blend_epi32(h, _mm256_set1_epi32(-1),
                                                     _mm256_setzero_si256()));
  } else {
    __m512d tx, ty;
    OrthographicTexelCoords(p.x, p.y, row.aspect, row.per_unit, row.ox, row.oy,
                            &tx, &ty);
    _mm256_mask_storeu_epi32(texel + x, k,
                             TexelIndex(tx, ty, row.tw, row.th, h));
  }
  _mm256_mask_storeu_ps(nx + x, k, _mm512_cvtpd_ps(f.x));
  _mm256_mask_storeu_ps(ny + x, k, _mm512_cvtpd_ps(f.y));
  _mm256_mask_storeu_ps(nz + x, k, _mm512_cvtpd_ps(f.z));
}

// The torus row, 32 samples at a time: four vectors of eight traced
// together, so that four chains of square roots are in flight (one chain
// waits on its square roots' latency; four were the fastest of 1 to 8 on
// the benchmark, docs/PERFORMANCE.md "Geometry at kernel speed"). Each lane
// takes the scalar loop's steps (at most 1000, while t <= t_end, a hit
// where the distance falls below 1e-10); a lane that stops waits, masked,
// for the others.
void TorusRow(const AnalyticRow& row, uint32_t* texel, float* nx, float* ny,
              float* nz) {
  constexpr int kSets = 4;
  for (int x0 = 0; x0 < row.w; x0 += 8 * kSets) {
    __mmask8 k[kSets], live[kSets], hit[kSets] = {};
    V3 o[kSets], d_world[kSets];
    TorusStart s[kSets];
    for (int j = 0; j < kSets; ++j) {
      const int x = x0 + 8 * j;
      k[j] = x < row.w ? RowLanes(row.w, x) : 0;
      V3 d_in;
      RowRays(row, x < row.w ? x : x0, k[j], &o[j], &d_in, &d_world[j]);
      s[j] = StartTorus(o[j], d_in, k[j]);
      live[j] = s[j].enter;
    }
    for (int i = 0; i < 1000; ++i) {
      __mmask8 any = 0;
      for (int j = 0; j < kSets; ++j) {
        live[j] &= _mm512_cmp_pd_mask(s[j].t, s[j].t_end, _CMP_LE_OQ);
        any |= live[j];
      }
      if (any == 0) break;
      for (int j = 0; j < kSets; ++j) {
        const __m512d dist = TorusDistance(Along(o[j], s[j].t, s[j].d));
        const __mmask8 done = live[j] & Lt(dist, Set(1e-10));
        hit[j] |= done;
        live[j] &= __mmask8(~done);
        s[j].t = _mm512_mask_add_pd(s[j].t, live[j], s[j].t, dist);
      }
    }
    for (int j = 0; j < kSets && k[j] != 0; ++j) {
      V3 p, n;
      FinishTorus(o[j], s[j].d, s[j].t, &p, &n);
      StoreSamples(row, x0 + 8 * j, k[j], hit[j], 0, p, n, d_world[j], texel,
                   nx, ny, nz);
    }
  }
}

}  // namespace

void TraceAnalyticRowAvx512(const AnalyticRow& row, uint32_t* texel, float* nx,
                            float* ny, float* nz) {
  if (row.object == AnalyticObject::kTorus) {
    TorusRow(row, texel, nx, ny, nz);
    return;
  }
  for (int x = 0; x < row.w; x += 8) {
    const __mmask8 k = RowLanes(row.w, x);
    V3 o, d, d_world;
    RowRays(row, x, k, &o, &d, &d_world);
    __mmask8 h = 0, cap = 0;
    V3 p, n;
    if (row.object == AnalyticObject::kPlane) {
      Plane(o, d, &h, &p, &n);
    } else if (row.object == AnalyticObject::kCylinder) {
      Cylinder(o, d, &h, &p, &n, &cap);
    } else {
      Sphere(o, d, &h, &p, &n);
    }
    StoreSamples(row, x, k, h, cap, p, n, d_world, texel, nx, ny, nz);
  }
}

void DepthTestAvx512(const MeshTriangle& t, bool perspective, int y0, int y1,
                     int x0, int x1, uint32_t k, double* depth_rows,
                     uint32_t* winner_rows, size_t stride) {
  const __m512d sx0 = Set(t.sx[0]), sx1 = Set(t.sx[1]), sx2 = Set(t.sx[2]);
  const __m512d area = Set(t.area), zero = Set(0.0);
  const __m512d w0 = Set(t.w[0]), w1 = Set(t.w[1]), w2 = Set(t.w[2]);
  const __m256i tri = _mm256_set1_epi32(int(k));
  for (int py = y0; py <= y1; ++py) {
    double* depth = depth_rows + size_t(py - y0) * stride;
    uint32_t* winner = winner_rows + size_t(py - y0) * stride;
    const __m512d cy = Set(double(py) + 0.5);
    const __m512d dy0 = Sub(Set(t.sy[0]), cy), dy1 = Sub(Set(t.sy[1]), cy),
                  dy2 = Sub(Set(t.sy[2]), cy);
    for (int x = x0; x <= x1; x += 8) {
      const __mmask8 lanes = RowLanes(x1 + 1, x);
      __m512d b[3];
      EdgeWeights(sx0, sx1, sx2, dy0, dy1, dy2, SampleCentres(x), area, b);
      // Outside where a weight is below 0 (a NaN weight is not: its depth
      // then fails the test below, as in the scalar code).
      const __mmask8 inside =
          lanes & __mmask8(~(Lt(b[0], zero) | Lt(b[1], zero) | Lt(b[2], zero)));
      if (inside == 0) continue;
      if (perspective) PerspectiveWeights(w0, w1, w2, b);
      const __m512d z = Add(Add(Mul(b[0], w0), Mul(b[1], w1)), Mul(b[2], w2));
      const __mmask8 nearer =
          inside & Lt(z, _mm512_maskz_loadu_pd(inside, depth + x));
      _mm512_mask_storeu_pd(depth + x, nearer, z);
      _mm256_mask_storeu_epi32(winner + x, nearer, tri);
    }
  }
}

void MeshAttributesRowAvx512(const MeshAttributes& m, int py,
                             const uint32_t* winner, uint32_t* texel, float* nx,
                             float* ny, float* nz) {
  const __m512d cy = Set(double(py) + 0.5);
  const __m256i none = _mm256_set1_epi32(-1);
  const double* tri = reinterpret_cast<const double*>(m.triangles);
  const int* tri_v = reinterpret_cast<const int*>(m.triangles);
  constexpr int kDoubles = sizeof(MeshTriangle) / 8;  // 12
  for (int x = 0; x < m.w; x += 8) {
    const __mmask8 k = RowLanes(m.w, x);
    const __m256i id = _mm256_maskz_loadu_epi32(k, winner + x);
    const __mmask8 h = k & _mm256_cmpneq_epi32_mask(id, none);
    if (h == 0) {
      _mm256_mask_storeu_epi32(texel + x, k, none);
      continue;
    }
    // The triangle's fields (MeshTriangle: sx 0-2, sy 3-5, w 6-8, area 9).
    const __m256i at = _mm256_mullo_epi32(id, _mm256_set1_epi32(kDoubles));
    auto field = [&](int f) {
      return _mm512_mask_i32gather_pd(
          Set(0.0), h, _mm256_add_epi32(at, _mm256_set1_epi32(f)), tri, 8);
    };
    const __m512d sx0 = field(0), sx1 = field(1), sx2 = field(2);
    const __m512d sy0 = field(3), sy1 = field(4), sy2 = field(5);
    const __m512d cx = SampleCentres(x);
    // RasterizeMesh's weights: inside (the depth test found it so).
    __m512d b[3];
    EdgeWeights(sx0, sx1, sx2, Sub(sy0, cy), Sub(sy1, cy), Sub(sy2, cy), cx,
                field(9), b);
    if (m.perspective) PerspectiveWeights(field(6), field(7), field(8), b);
    // The vertices, and b0 a0 + b1 a1 + b2 a2 of their attributes.
    const __m256i at_v =
        _mm256_mullo_epi32(id, _mm256_set1_epi32(2 * kDoubles));
    __m256i v[3];
    for (int j = 0; j < 3; ++j) {
      v[j] = _mm256_mmask_i32gather_epi32(
          _mm256_setzero_si256(), h,
          _mm256_add_epi32(at_v, _mm256_set1_epi32(20 + j)), tri_v, 4);
    }
    auto blend = [&](const float* attr, int per_vertex, int c) {
      __m512d a[3];
      for (int j = 0; j < 3; ++j) {
        const __m256i index = _mm256_add_epi32(
            _mm256_mullo_epi32(v[j], _mm256_set1_epi32(per_vertex)),
            _mm256_set1_epi32(c));
        a[j] = _mm512_cvtps_pd(
            _mm256_mmask_i32gather_ps(_mm256_setzero_ps(), h, index, attr, 4));
      }
      return Add(Add(Mul(b[0], a[0]), Mul(b[1], a[1])), Mul(b[2], a[2]));
    };
    const V3 n = {blend(m.normals, 3, 0), blend(m.normals, 3, 1),
                  blend(m.normals, 3, 2)};
    __m512d tx, ty;
    if (m.uv_mapping) {
      // x = u tw / scale + ox, y = (1 - v) th / scale + oy.
      tx = Add(Div(Mul(blend(m.uvs, 2, 0), Set(double(m.tw))), Set(m.scale)),
               Set(m.ox));
      ty = Add(Div(Mul(Sub(Set(1.0), blend(m.uvs, 2, 1)), Set(double(m.th))),
                   Set(m.scale)),
               Set(m.oy));
    } else {
      OrthographicTexelCoords(blend(m.positions, 3, 0),
                              blend(m.positions, 3, 1), m.map_aspect,
                              m.per_unit, m.ox, m.oy, &tx, &ty);
    }
    // Camera::Ray's direction at the sample.
    V3 d;
    if (m.perspective) {
      const __m512d qx =
          Mul(Sub(Mul(Div(cx, Set(double(m.w))), Set(2.0)), Set(1.0)),
              Set(m.aspect));
      const __m512d qy =
          Sub(Set(1.0), Mul(Div(cy, Set(double(m.h))), Set(2.0)));
      d = Normalize({qx, qy, Set(-m.distance)});
    } else {
      d = {Set(0.0), Set(0.0), Set(-1.0)};
    }
    const V3 f = Facing(m.rot, n, d);
    _mm256_mask_storeu_epi32(texel + x, k, TexelIndex(tx, ty, m.tw, m.th, h));
    _mm256_mask_storeu_ps(nx + x, h, _mm512_cvtpd_ps(f.x));
    _mm256_mask_storeu_ps(ny + x, h, _mm512_cvtpd_ps(f.y));
    _mm256_mask_storeu_ps(nz + x, h, _mm512_cvtpd_ps(f.z));
  }
}

}  // namespace relief::stimuli::internal
