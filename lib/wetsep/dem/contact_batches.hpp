// The DEM force pass's batches (forces.cpp only): contacts gathered into vector lanes, evaluated
// by contact_lane() for a batch at a time, and the gathers and stores of the lanes.
#pragma once

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "wetsep/dem/solid_detail.hpp"
#include "wetsep/models/contact.hpp"

namespace wetsep {
// In an unnamed namespace (this header is forces.cpp's alone): internal linkage lets the
// compiler treat the batch functions as local ones (what they clobber at a call, cloning).
namespace {
#if defined(__AVX2__)
// The gathers into the lanes, four contacts at a time: a vector as (x, y, z, 0), and four of them
// (rows) stored as the lanes' x, y and z (columns, 32-byte aligned).
inline __m256d load3(const Vec3& v) {
  return _mm256_maskload_pd(v.data(), _mm256_setr_epi64x(-1, -1, -1, 0));
}
// A product the compiler must round before it is used (no contraction into a fused
// multiply-add), as in the scalar code it stands for.
inline __m256d rounded_product(__m256d a, __m256d b) {
  __m256d p = _mm256_mul_pd(a, b);
  asm("" : "+x"(p));
  return p;
}
inline void store_columns(const __m256d* r, double* cx, double* cy, double* cz) {
  const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]);  // x0 x1 z0 z1
  const __m256d t1 = _mm256_unpackhi_pd(r[0], r[1]);  // y0 y1 0 0
  const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]);  // x2 x3 z2 z3
  const __m256d t3 = _mm256_unpackhi_pd(r[2], r[3]);  // y2 y3 0 0
  _mm256_store_pd(cx, _mm256_permute2f128_pd(t0, t2, 0x20));
  _mm256_store_pd(cy, _mm256_permute2f128_pd(t1, t3, 0x20));
  _mm256_store_pd(cz, _mm256_permute2f128_pd(t0, t2, 0x31));
}
#endif

// The queues of one thread: touching particle pairs and wall contacts waiting for a batched
// evaluation, one array per quantity (lanes).
constexpr int kLanes = 32;
struct LaneMaterials {  // per lane, when the lanes' pair materials differ
  alignas(64) int index[kLanes];
  alignas(64) double e_star[kLanes], g_star[kLanes], friction[kLanes], rolling[kLanes];
  alignas(64) double alpha_n[kLanes], beta_t[kLanes], cn_damp[kLanes], ct_damp[kLanes];
  // The common material when every contact of the step has the same one (decided for the whole
  // step, not per batch, so that a contact is computed the same way in whatever batch it
  // falls); otherwise fills the arrays.
  const PairMaterial* gather(const std::vector<PairMaterial>& pair, bool one_material) {
    if (one_material) return &pair[index[0]];
    for (int a = 0; a < kLanes; ++a) {
      const PairMaterial& pm = pair[index[a]];
      e_star[a] = pm.e_star;
      g_star[a] = pm.g_star;
      friction[a] = pm.friction;
      rolling[a] = pm.rolling_friction;
      alpha_n[a] = pm.alpha_n;
      beta_t[a] = pm.beta_t;
      cn_damp[a] = pm.cn_damp;
      ct_damp[a] = pm.ct_damp;
    }
    return nullptr;
  }
  // Lane a's material, member by member (a copy of the whole struct would not vectorise).
  [[gnu::always_inline]] void lane(int a, const PairMaterial& common, PairMaterial& pm) const {
    pm.clip_attractive = common.clip_attractive;
    pm.k_linear = common.k_linear;
    pm.kt_ratio = common.kt_ratio;
    pm.e_star = e_star[a];
    pm.g_star = g_star[a];
    pm.friction = friction[a];
    pm.rolling_friction = rolling[a];
    pm.alpha_n = alpha_n[a];
    pm.beta_t = beta_t[a];
    pm.cn_damp = cn_damp[a];
    pm.ct_damp = ct_damp[a];
  }
};
struct LaneOutput {
  alignas(64) double fx[kLanes], fy[kLanes], fz[kLanes], cx[kLanes], cy[kLanes], cz[kLanes];
  alignas(64) double mx[kLanes], my[kLanes], mz[kLanes];
  alignas(64) double hx[kLanes], hy[kLanes], hz[kLanes];  // the history, in and out
  [[gnu::always_inline]] void store(int a, const LaneContact& c) {
    fx[a] = c.fx;
    fy[a] = c.fy;
    fz[a] = c.fz;
    cx[a] = c.cx;
    cy[a] = c.cy;
    cz[a] = c.cz;
    mx[a] = c.mx;
    my[a] = c.my;
    mz[a] = c.mz;
  }
};
struct PairBatch {
  int k[kLanes], i[kLanes], mk[kLanes];
  alignas(64) double d2[kLanes], dx[kLanes], dy[kLanes], dz[kLanes], ri[kLanes], rj[kLanes];
  alignas(64) double mi[kLanes], mj[kLanes], dvx[kLanes], dvy[kLanes], dvz[kLanes];
  alignas(64) double wx[kLanes], wy[kLanes], wz[kLanes], ox[kLanes], oy[kLanes], oz[kLanes];
  LaneMaterials mat;
  LaneOutput out;
  void pad(int nb) {  // lanes nb.. as copies of lane 0 (nb > 0)
    for (double* f : {d2,  dx, dy, dz, ri, rj, mi, mj,     dvx,    dvy,
                      dvz, wx, wy, wz, ox, oy, oz, out.hx, out.hy, out.hz})
      for (int a = nb; a < kLanes; ++a) f[a] = f[0];
    for (int a = nb; a < kLanes; ++a) mat.index[a] = mat.index[0];
  }
};
struct WallBatch {
  int i[kLanes];
  Vec3* xi[kLanes];  // the history in the particle's wall slot
  alignas(64) double nx[kLanes], ny[kLanes], nz[kLanes], overlap[kLanes], r[kLanes], m[kLanes];
  alignas(64) double vx[kLanes], vy[kLanes], vz[kLanes], ox[kLanes], oy[kLanes], oz[kLanes];
  LaneMaterials mat;
  LaneOutput out;
  void pad(int nb) {  // lanes nb.. as copies of lane 0 (nb > 0)
    for (double* f : {nx, ny, nz, overlap, r, m, vx, vy, vz, ox, oy, oz, out.hx, out.hy, out.hz})
      for (int a = nb; a < kLanes; ++a) f[a] = f[0];
    for (int a = nb; a < kLanes; ++a) mat.index[a] = mat.index[0];
  }
};

// One vectorised loop over the lanes of a batch: with a common material or each lane's own.
// It always runs over all kLanes lanes (a partly filled batch is padded with copies of its first
// lane), so that every contact is computed by the same vector instructions wherever it falls in
// a batch: the results do not depend on how the contacts were grouped (thread count, neighbour
// list contents), which keeps restarts bit-identical.
template <class N, class T, class R>
void evaluate_pairs(PairBatch& b, const PairMaterial* common, const PairMaterial& any, double dt) {
  if (common) {
    for (int a = 0; a < kLanes; ++a)
      b.out.store(a, evaluate_contact_lane<N, T, R>(
                         *common, b.dx[a], b.dy[a], b.dz[a], b.d2[a], b.ri[a], b.rj[a], b.mi[a],
                         b.mj[a], b.dvx[a], b.dvy[a], b.dvz[a], b.wx[a], b.wy[a], b.wz[a], b.ox[a],
                         b.oy[a], b.oz[a], b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
  } else {
    for (int a = 0; a < kLanes; ++a) {
      PairMaterial pm;
      b.mat.lane(a, any, pm);
      b.out.store(a, evaluate_contact_lane<N, T, R>(
                         pm, b.dx[a], b.dy[a], b.dz[a], b.d2[a], b.ri[a], b.rj[a], b.mi[a], b.mj[a],
                         b.dvx[a], b.dvy[a], b.dvz[a], b.wx[a], b.wy[a], b.wz[a], b.ox[a], b.oy[a],
                         b.oz[a], b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
    }
  }
}
template <class N, class T, class R>
void evaluate_walls(WallBatch& b, const PairMaterial* common, const PairMaterial& any, double dt) {
  if (common) {
    for (int a = 0; a < kLanes; ++a)
      b.out.store(a,
                  contact_lane<N, T, R>(*common, b.nx[a], b.ny[a], b.nz[a], b.overlap[a], b.vx[a],
                                        b.vy[a], b.vz[a], b.ox[a], b.oy[a], b.oz[a], b.r[a], b.m[a],
                                        b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
  } else {
    for (int a = 0; a < kLanes; ++a) {
      PairMaterial pm;
      b.mat.lane(a, any, pm);
      b.out.store(a, contact_lane<N, T, R>(pm, b.nx[a], b.ny[a], b.nz[a], b.overlap[a], b.vx[a],
                                           b.vy[a], b.vz[a], b.ox[a], b.oy[a], b.oz[a], b.r[a],
                                           b.m[a], b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
    }
  }
}

}  // namespace
}  // namespace wetsep
