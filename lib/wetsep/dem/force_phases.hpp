// The phases of the DEM's force pass (forces.cpp's alone, after contact_batches.hpp): the
// arrays and lists of an evaluation (ForceLists), the pair contacts of a thread's particles
// (contact test, queue, batches), the particles' sums, and the wall contacts. Each runs on one
// thread's range of particles inside the pass's parallel region (forces_impl()).
#pragma once

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cstddef>

#include "wetsep/dem/contact_batches.hpp"
#include "wetsep/dem/solid_system.hpp"

namespace wetsep {

// The arrays and lists of one force evaluation, as forces_impl() takes them (the lists again
// after a remake): what its phases (pair_contacts, pair_sums, wall_contacts) read and write.
// (A particle's entries are [start[i], end[i]); those of consecutive particles follow one
// another within the range of one thread.)
struct SolidSystem::ForceLists {
  int n = 0, n_mat = 0;
  const Vec3 *x = nullptr, *v = nullptr, *om = nullptr;
  const double *rad = nullptr, *mass = nullptr;
  const int* mat = nullptr;
  Vec3* hist = nullptr;  // the contact history, per entry
  const int *owned_start = nullptr, *owned_end = nullptr;
  const int *partner_start = nullptr, *partner_end = nullptr, *partner_k = nullptr;
  const OwnedEntry* owned = nullptr;
  SlotForce* sfc = nullptr;
  Vec3* sm = nullptr;
  int* on = nullptr;
  Vec3 *own_f = nullptr, *own_t = nullptr;  // the owner's sums of its pairs
  int* own_c = nullptr;
  Vec3 *force = nullptr, *torque = nullptr;
  int* contacts = nullptr;
  const PairMaterial* any_pm = nullptr;
  bool one_pair_material = false, one_wall_material = false, periodic = false, has_walls = false;
};

// The np queued contacts qe[0, np) with their squared distances qd2: their lanes gathered
// (four at a time with AVX2, as columns), the contacts evaluated by one vectorised loop, and the
// results stored: the history, the force and ft x n in the partner's entry, the owner's sums.
template <class N, class T, class R, class Batch>
[[gnu::always_inline]] inline void SolidSystem::evaluate_pair_queue(const ForceLists& fl, Batch& pb,
                                                                    const OwnedEntry* qe,
                                                                    const double* qd2, int np,
                                                                    double dt) {
  const int n_mat = fl.n_mat;
  const Vec3* const x = fl.x;
  const Vec3* const v = fl.v;
  const Vec3* const om = fl.om;
  const double* const rad = fl.rad;
  const double* const mass = fl.mass;
  const int* const mat = fl.mat;
  Vec3* const hist = fl.hist;
  SlotForce* const sfc = fl.sfc;
  Vec3* const sm = fl.sm;
  Vec3* const own_f = fl.own_f;
  Vec3* const own_t = fl.own_t;
  int* const own_c = fl.own_c;
  const bool one_pair_material = fl.one_pair_material, periodic = fl.periodic;
  const PairMaterial& any_pm = *fl.any_pm;
  const int q0 = 0;  // (qe and qd2 start at the first queued contact)
  const Vec3* const X = x;
  const Vec3* const V = v;
  const Vec3* const OM = om;
  int a = 0;
#if defined(__AVX2__)
  if (!periodic)
    for (; a + 4 <= np; a += 4) {  // the vectors four contacts at a time, as columns
      __m256d d[4], dv[4], w[4], h[4];
      for (int l = 0; l < 4; ++l) {
        const OwnedEntry& e = qe[q0 + a + l];
        const int k = e.k, i = e.i, j = e.j;
        pb.k[a + l] = k;
        pb.i[a + l] = i;
        pb.mk[a + l] = e.mk;
        pb.d2[a + l] = qd2[q0 + a + l];
        const double ri = rad[i], rj = rad[j];
        pb.ri[a + l] = ri;
        pb.rj[a + l] = rj;
        pb.mi[a + l] = mass[i];
        pb.mj[a + l] = mass[j];
        d[l] = _mm256_sub_pd(load3(X[i]), load3(X[j]));
        dv[l] = _mm256_sub_pd(load3(V[i]), load3(V[j]));
        w[l] = _mm256_fmadd_pd(_mm256_set1_pd(rj), load3(OM[j]),  // rj wj + (ri wi)
                               rounded_product(_mm256_set1_pd(ri), load3(OM[i])));
        h[l] = load3(hist[k]);
        if (!one_pair_material) pb.mat.index[a + l] = mat[i] * n_mat + mat[j];
      }
      store_columns(d, pb.dx + a, pb.dy + a, pb.dz + a);
      store_columns(dv, pb.dvx + a, pb.dvy + a, pb.dvz + a);
      store_columns(w, pb.wx + a, pb.wy + a, pb.wz + a);
      store_columns(h, pb.out.hx + a, pb.out.hy + a, pb.out.hz + a);
      if constexpr (R::active)
        for (int l = 0; l < 4; ++l) {
          const OwnedEntry& e = qe[q0 + a + l];
          const Vec3 orel = OM[e.i] - OM[e.j];
          pb.ox[a + l] = orel.x();
          pb.oy[a + l] = orel.y();
          pb.oz[a + l] = orel.z();
        }
    }
#endif
  for (; a < np; ++a) {
    const OwnedEntry& e = qe[q0 + a];
    const int k = e.k, i = e.i, j = e.j;
    pb.k[a] = k;
    pb.i[a] = i;
    pb.mk[a] = e.mk;
    pb.d2[a] = qd2[q0 + a];  // the evaluation uses this very value (no second rounding)
    const Vec3 d = periodic ? grid_.periodic_delta(X[i] - X[j]) : Vec3(X[i] - X[j]);
    pb.dx[a] = d.x();
    pb.dy[a] = d.y();
    pb.dz[a] = d.z();
    const double ri = rad[i], rj = rad[j];
    pb.ri[a] = ri;
    pb.rj[a] = rj;
    pb.mi[a] = mass[i];
    pb.mj[a] = mass[j];
    const Vec3 dv = V[i] - V[j];
#if defined(__AVX2__)
    // As the four-lane path computes it (one rounding fewer in the rj term).
    const Vec3 w(std::fma(rj, OM[j].x(), ri * OM[i].x()), std::fma(rj, OM[j].y(), ri * OM[i].y()),
                 std::fma(rj, OM[j].z(), ri * OM[i].z()));
#else
    const Vec3 w = ri * OM[i] + rj * OM[j];
#endif
    pb.dvx[a] = dv.x();
    pb.dvy[a] = dv.y();
    pb.dvz[a] = dv.z();
    pb.wx[a] = w.x();
    pb.wy[a] = w.y();
    pb.wz[a] = w.z();
    if constexpr (R::active) {  // (without rolling resistance they stay zero, from below)
      const Vec3 orel = OM[i] - OM[j];
      pb.ox[a] = orel.x();
      pb.oy[a] = orel.y();
      pb.oz[a] = orel.z();
    }
    pb.out.hx[a] = hist[k].x();
    pb.out.hy[a] = hist[k].y();
    pb.out.hz[a] = hist[k].z();
    if (!one_pair_material) pb.mat.index[a] = mat[i] * n_mat + mat[j];
  }
  pb.pad(np);
  evaluate_pairs<N, T, R>(pb, pb.mat.gather(pair_, one_pair_material), any_pm, dt);
  Vec3* const H = hist;
  SlotForce* const SFC = sfc;
  Vec3* const OF = own_f;
  Vec3* const OT = own_t;
  for (int a = 0; a < np; ++a) {
    const int k = pb.k[a], i = pb.i[a], mk = pb.mk[a];
    H[k] = Vec3(pb.out.hx[a], pb.out.hy[a], pb.out.hz[a]);
    const Vec3 f(pb.out.fx[a], pb.out.fy[a], pb.out.fz[a]);
    const Vec3 c(pb.out.cx[a], pb.out.cy[a], pb.out.cz[a]);
    SFC[mk] = {f, c};  // in the partner's entry, where its sum reads it
    OF[i] += f;
    OT[i] += pb.ri[a] * c;
    if constexpr (R::active) {
      const Vec3 m(pb.out.mx[a], pb.out.my[a], pb.out.mz[a]);
      sm[mk] = m;
      OT[i] += m;
    }
    ++own_c[i];
  }
}

// 1. The owner (lower index) evaluates each pair of its particles [mine_begin, mine_end).
template <class N, class T, class R>
[[gnu::always_inline]] inline void SolidSystem::pair_contacts(const ForceLists& fl, int mine_begin,
                                                              int mine_end, double dt) {
  const int n = fl.n, n_mat = fl.n_mat;
  const Vec3* const x = fl.x;
  const double* const rad = fl.rad;
  const int* const mat = fl.mat;
  Vec3* const hist = fl.hist;
  const int* const owned_start = fl.owned_start;
  const int* const owned_end = fl.owned_end;
  const OwnedEntry* const owned = fl.owned;
  SlotForce* const sfc = fl.sfc;
  Vec3* const sm = fl.sm;
  int* const on = fl.on;
  Vec3* const own_f = fl.own_f;
  Vec3* const own_t = fl.own_t;
  int* const own_c = fl.own_c;
  const bool one_pair_material = fl.one_pair_material, periodic = fl.periodic;
  constexpr int kQueue = 256;
  OwnedEntry qe[kQueue];
  double qd2[kQueue];
  int nq = 0;
  PairBatch pb;
  // What the lanes hold but no law reads: zero once, not per contact.
  if constexpr (!R::active)
    for (int a = 0; a < kLanes; ++a) pb.ox[a] = pb.oy[a] = pb.oz[a] = 0.0;
  if (one_pair_material && n > 0)  // every lane's material is that of the first particle
    for (int a = 0; a < kLanes; ++a) pb.mat.index[a] = mat[0] * n_mat + mat[0];
  // Evaluate the np queued contacts from position q0 (np <= kLanes).
  auto evaluate_queued = [&](int q0, int np) {
    evaluate_pair_queue<N, T, R>(fl, pb, qe + q0, qd2 + q0, np, dt);
  };
  // Evaluate the queue in full batches (all: the rest too, padded); the rest moves to the
  // front.
  auto drain = [&](bool all) {
    int q0 = 0;
    for (; q0 + kLanes <= nq; q0 += kLanes) evaluate_queued(q0, kLanes);
    if (all && q0 < nq) evaluate_queued(q0, nq - q0), q0 = nq;
    for (int a = q0; a < nq; ++a) qe[a - q0] = qe[a], qd2[a - q0] = qd2[a];
    nq -= q0;
  };
  const CellGrid& grid = grid_;
  // The thread's particles in the pair phase: their sums start at zero.
  for (int i = mine_begin; i < mine_end; ++i) {
    own_f[i].setZero();
    own_t[i].setZero();
    own_c[i] = 0;
  }
  // The contact test runs over the owned entries of those particles in one flat loop (owner
  // and entry per owned entry, in the lists' order), without a loop per particle.
  const bool any_mine = mine_begin < mine_end;  // (none after a failed remake)
  const int m_end = any_mine ? owned_end[mine_end - 1] : 0;
  for (int m = any_mine ? owned_start[mine_begin] : 0; m < m_end;) {
    // As many entries as the queue has room for.
    const int chunk_end = std::min(m_end, m + (kQueue - nq));
    int nql = nq;
    // The entry's result: queued if touching; its state updated when it changes.
    auto tested = [&](const OwnedEntry& e, double dist2, int c) {
      qe[nql] = e;
      qd2[nql] = dist2;
      nql += c;
      if (on[e.k] != c) {  // a contact closes or opens (rare, so predictable)
        on[e.k] = c;       // the owner's entry: in contact at this evaluation
        on[e.mk] = c;      // and the partner's, for its count
        if (!c) {          // opens: no force, no history
          hist[e.k].setZero();
          sfc[e.mk].f.setZero();
          sfc[e.mk].c.setZero();
          if constexpr (R::active) sm[e.mk].setZero();
        }
      }
    };
#if defined(__AVX2__)
    if (!periodic)  // four entries at a time, the distances as Eigen's squaredNorm() has them
      for (; m + 4 <= chunk_end; m += 4) {
        const OwnedEntry* e = owned + m;
        __m256d r[4];
        for (int l = 0; l < 4; ++l) r[l] = _mm256_sub_pd(load3(x[e[l].i]), load3(x[e[l].j]));
        const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]), t1 = _mm256_unpackhi_pd(r[0], r[1]);
        const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]), t3 = _mm256_unpackhi_pd(r[2], r[3]);
        const __m256d dx = _mm256_permute2f128_pd(t0, t2, 0x20);
        const __m256d dy = _mm256_permute2f128_pd(t1, t3, 0x20);
        const __m256d dz = _mm256_permute2f128_pd(t0, t2, 0x31);
        const __m256d d2 = _mm256_fmadd_pd(
            dz, dz, _mm256_add_pd(rounded_product(dx, dx), rounded_product(dy, dy)));
        const __m256d rs = _mm256_setr_pd(rad[e[0].i] + rad[e[0].j], rad[e[1].i] + rad[e[1].j],
                                          rad[e[2].i] + rad[e[2].j], rad[e[3].i] + rad[e[3].j]);
        const int touch = _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(rs, rs), _CMP_LT_OQ));
        alignas(32) double d2a[4];
        _mm256_store_pd(d2a, d2);
        for (int l = 0; l < 4; ++l) tested(e[l], d2a[l], (touch >> l) & 1);
      }
#endif
    for (; m < chunk_end; ++m) {
      const OwnedEntry e = owned[m];
      const int i = e.i, j = e.j;
      const double rs = rad[i] + rad[j];
      const Vec3 dij = periodic ? grid.periodic_delta(x[i] - x[j]) : Vec3(x[i] - x[j]);
      const double dist2 = dij.squaredNorm();
      tested(e, dist2, dist2 < rs * rs);
    }
    nq = nql;
    if (nq >= kLanes) drain(false);
  }
  drain(true);
}

// 2. The sums of the particles [sum_begin, sum_end): gravity, their own pairs, and the pairs
// their partners own.
template <class R>
[[gnu::always_inline]] inline void SolidSystem::pair_sums(const ForceLists& fl, int sum_begin,
                                                          int sum_end) {
  const double* const rad = fl.rad;
  const double* const mass = fl.mass;
  const int* const partner_start = fl.partner_start;
  const int* const partner_end = fl.partner_end;
  const int* const partner_k = fl.partner_k;
  const SlotForce* const sfc = fl.sfc;
  const Vec3* const sm = fl.sm;
  const int* const on = fl.on;
  const Vec3* const own_f = fl.own_f;
  const Vec3* const own_t = fl.own_t;
  const int* const own_c = fl.own_c;
  Vec3* const force = fl.force;
  Vec3* const torque = fl.torque;
  int* const contacts = fl.contacts;
  // 2. Each particle's sum: its own pairs' sums, then the pairs its partners own (the entries
  // with j < i, a prefix of its list), then its wall contacts.
  auto pair_sum = [&](int i) {
    Vec3 f = mass[i] * gravity_ + own_f[i];
    Vec3 tq = own_t[i];
    int count = own_c[i];
    const double ri = rad[i];
    int a = partner_start[i];
    const int a_end = partner_end[i];
    for (; a < a_end; ++a) {
      const int k = partner_k[a];  // stored here by the owner; zero if open
      f -= sfc[k].f;
      tq += ri * sfc[k].c;
      if constexpr (R::active) tq -= sm[k];
      count += on[k];
    }
    force[i] = f;
    torque[i] = tq;
    contacts[i] = count;
  };
  for (int i = sum_begin; i < sum_end; ++i) pair_sum(i);
}

// 2 (continued). The wall contacts of the particles [sum_begin, sum_end), added to their sums.
template <class N, class T, class R>
[[gnu::always_inline]] inline void SolidSystem::wall_contacts(const ForceLists& fl, int sum_begin,
                                                              int sum_end, double dt) {
  const int n = fl.n, n_mat = fl.n_mat;
  const Vec3* const x = fl.x;
  const double* const rad = fl.rad;
  const double* const mass = fl.mass;
  const int* const mat = fl.mat;
  Vec3* const force = fl.force;
  Vec3* const torque = fl.torque;
  int* const contacts = fl.contacts;
  const bool one_wall_material = fl.one_wall_material;
  const PairMaterial& any_pm = *fl.any_pm;
  // Wall contacts are queued too and evaluated in batches; their forces are added to the
  // particle's sum.
  WallBatch wb;
  if constexpr (!R::active)
    for (int a = 0; a < kLanes; ++a) wb.ox[a] = wb.oy[a] = wb.oz[a] = 0.0;
  if (one_wall_material && n > 0)  // one material for all particles and walls
    for (int a = 0; a < kLanes; ++a) wb.mat.index[a] = mat[0] * n_mat + walls_[0]->material();
  int nwb = 0;
  auto flush_walls = [&]() {
    if (nwb == 0) return;
    wb.pad(nwb);
    evaluate_walls<N, T, R>(wb, wb.mat.gather(pair_, one_wall_material), any_pm, dt);
    for (int a = 0; a < nwb; ++a) {
      const int i = wb.i[a];
      *wb.xi[a] = Vec3(wb.out.hx[a], wb.out.hy[a], wb.out.hz[a]);
      force[i] += Vec3(wb.out.fx[a], wb.out.fy[a], wb.out.fz[a]);
      torque[i] += wb.r[a] * Vec3(wb.out.cx[a], wb.out.cy[a], wb.out.cz[a]);
      if constexpr (R::active) torque[i] += Vec3(wb.out.mx[a], wb.out.my[a], wb.out.mz[a]);
      ++contacts[i];
    }
    nwb = 0;
  };
  auto push = [&](int i, Vec3* xi, const Vec3& nrm, double overlap, const Vec3& v_rel,
                  const Vec3& omega_rel, int pm) {
    wb.i[nwb] = i;
    wb.xi[nwb] = xi;
    wb.nx[nwb] = nrm.x();
    wb.ny[nwb] = nrm.y();
    wb.nz[nwb] = nrm.z();
    wb.overlap[nwb] = overlap;
    wb.r[nwb] = rad[i];
    wb.m[nwb] = mass[i];
    wb.vx[nwb] = v_rel.x();
    wb.vy[nwb] = v_rel.y();
    wb.vz[nwb] = v_rel.z();
    if constexpr (R::active) {
      wb.ox[nwb] = omega_rel.x();
      wb.oy[nwb] = omega_rel.y();
      wb.oz[nwb] = omega_rel.z();
    }
    wb.out.hx[nwb] = xi->x();
    wb.out.hy[nwb] = xi->y();
    wb.out.hz[nwb] = xi->z();
    if (!one_wall_material) wb.mat.index[nwb] = pm;
    if (++nwb == kLanes) flush_walls();
  };
  // The wall broad phase: a particle within the skip radius of its last refresh (see
  // WallContacts::skip2) can touch nothing. The test runs without branches and queues the others
  // (particle, wall), which wall_contact() then handles one by one: a particle's walls keep
  // their order, so its force sums in the same order.
  constexpr int kWallQueue = 256;
  int wq_i[kWallQueue], wq_w[kWallQueue];
  double wq_m2[kWallQueue];
  int nwq = 0;
  const std::size_t nw = walls_.size();
  auto drain_walls = [&]() {
    for (int a = 0; a < nwq; ++a) wall_contact(wq_i[a], wq_w[a], wq_m2[a], push);
    nwq = 0;
  };
  // The particles [b, e) queued wall by wall: a particle's walls keep their order.
  auto queue_walls = [&](int b, int e) {
    for (std::size_t w = 0; w < nw; ++w) {
      const WallPose& pose = wall_pose_[w];
      const bool moving = walls_[w]->moving();
      const Vec3* const ref = wc_.ref.data();
      const double* const skip2 = wc_.skip2.data();
      for (int i = b; i < e; ++i) {
        const std::size_t k = static_cast<std::size_t>(i) * nw + w;
        const double moved2 = ((moving ? pose.to_reference(x[i]) : x[i]) - ref[k]).squaredNorm();
        wq_i[nwq] = i;
        wq_w[nwq] = static_cast<int>(w);
        wq_m2[nwq] = moved2;
        nwq += !(moved2 < skip2[k]);
        if (nwq == kWallQueue) drain_walls();
      }
    }
  };
  queue_walls(sum_begin, sum_end);
  drain_walls();
  flush_walls();
}

}  // namespace wetsep
