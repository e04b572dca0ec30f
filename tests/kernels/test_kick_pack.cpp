// The kick sweep on packs (solver/particles/kick.hpp, kernels/core/simd.hpp): with Di Felice drag
// (elementary.hpp's exp/log) every particle's new velocity is bit for bit the scalar formula,
// whether a pack, a single batch or the scalar tail computed it; kick_drift equals kick then
// drift bit for bit; the result does not depend on the thread count; a law without pack support
// (Schiller-Naumann) still runs batch by batch.
#include <doctest/doctest.h>

#include <omp.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

#include "kernels/drag/di_felice.hpp"
#include "kernels/drag/schiller_naumann.hpp"
#include "kernels/integrate/exponential.hpp"
#include "solver/particles/kick.hpp"

using namespace sluice;

namespace {

// A coupled-style store: fluid velocity and alpha_f at every particle, slips over 0..0.6 m/s,
// alpha_f over [0.35, 1], d over 0.1..1 mm. n = 2 blocks + 37: packs, batches and a scalar tail
// in the last block, and an OpenMP loop over blocks.
ParticleStore make_store(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  ParticleStore s(FieldSet{.omega = false, .fluid_at_p = true});
  s.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.id[i] = i;
    s.d[i] = 1e-4 + 9e-4 * uni(rng);
    for (int k = 0; k < 3; ++k) {
      s.x[k][i] = uni(rng);
      s.u[k][i] = 0.2 * (uni(rng) - 0.5);
      s.u_f[k][i] = s.u[k][i] + 0.7 * (uni(rng) - 0.5);
    }
    s.alpha_f[i] = 0.35 + 0.65 * uni(rng);
  }
  // Zero slip exactly on some particles (Re_p = 0: log gives -inf, the law its Stokes limit).
  for (std::size_t i = 0; i < n; i += 97)
    for (int k = 0; k < 3; ++k) s.u_f[k][i] = s.u[k][i];
  return s;
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

bool same_state(const ParticleStore& a, const ParticleStore& b) {
  for (int k = 0; k < 3; ++k)
    if (std::memcmp(a.u[k].data(), b.u[k].data(), a.size() * sizeof(double)) != 0 ||
        std::memcmp(a.x[k].data(), b.x[k].data(), a.size() * sizeof(double)) != 0)
      return false;
  return true;
}

constexpr std::size_t n_test = 2 * 1024 + 37;

}  // namespace

TEST_CASE("kick on packs: every particle bit for bit the scalar formula (Di Felice, exponential)") {
  ParticleStore s = make_store(n_test, 11);
  const ParticleStore ref = s;
  const FluidProps fluid{};
  const KickParams kp{};
  const double h = 2e-3;
  std::vector<double> share(n_test);
  for (std::size_t i = 0; i < n_test; ++i) share[i] = 0.4 + 0.6 * std::fmod(0.618 * static_cast<double>(i), 1.0);
  for (bool with_share : {false, true}) {
    CAPTURE(with_share);
    ParticleStore t = ref;
    LocalAccel extra;
    if (with_share) extra.drag_share = share.data();
    kick(t, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, h, {}, extra);
    // The scalar formula, in the sweep's order of operations (1/m before the law; beta times it).
    const double c = 6.0 / (std::numbers::pi * kp.rho_p);
    int mismatches = 0;
    for (std::size_t i = 0; i < n_test; ++i) {
      const double d = ref.d[i], d3 = d * d * d;
      const double inv_m = with_share ? c / (d3 * share[i]) : c / d3;
      const double sx = ref.u_f[0][i] - ref.u[0][i], sy = ref.u_f[1][i] - ref.u[1][i], sz = ref.u_f[2][i] - ref.u[2][i];
      const double slip = std::sqrt(sx * sx + sy * sy + sz * sz);
      const double bom = drag::DiFelice{}.beta(slip, ref.alpha_f[i], fluid.rho_f, fluid.mu_f, d) * inv_m;
      const double acc[3] = {kp.accel.x, kp.accel.y, kp.accel.z};
      for (int k = 0; k < 3; ++k) {
        const double expect = integrate::exponential_update(ref.u[k][i], ref.u_f[k][i], acc[k], bom, h);
        if (!same_bits(t.u[k][i], expect)) ++mismatches;
      }
    }
    // Identical arithmetic on every path (elementary.hpp, correctly rounded sqrt and division,
    // explicit fused multiply-adds only): not one bit may differ.
    CHECK(mismatches == 0);
    CHECK(same_state(s, ref));  // the reference store untouched (t is a copy)
  }
}

TEST_CASE("kick_drift: bit for bit kick followed by x += u h_drift, also with the coupling outputs") {
  const FluidProps fluid{};
  const KickParams kp{};
  const double h = 1e-3, hd = 2e-3;
  ParticleStore a = make_store(n_test, 5), b = a;
  std::vector<double> ja[3], jb[3], la(n_test, 0.0), lb(n_test, 0.0);
  for (int k = 0; k < 3; ++k) {
    ja[k].assign(n_test, 0.0);
    jb[k].assign(n_test, 0.0);
  }
  DragImpulseOut oa{{ja[0].data(), ja[1].data(), ja[2].data()}, la.data()};
  DragImpulseOut ob{{jb[0].data(), jb[1].data(), jb[2].data()}, lb.data()};
  kick(a, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, h, oa);
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < n_test; ++i) a.x[k][i] += a.u[k][i] * hd;
  kick_drift(b, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, h, hd, ob);
  CHECK(same_state(a, b));
  for (int k = 0; k < 3; ++k) CHECK(std::memcmp(ja[k].data(), jb[k].data(), n_test * sizeof(double)) == 0);
  CHECK(std::memcmp(la.data(), lb.data(), n_test * sizeof(double)) == 0);
  // NoDrag: the plain kick and drift.
  ParticleStore c = make_store(n_test, 6), e = c;
  kick(c, drag::NoDrag{}, integrate::Exponential{}, fluid, kp, h);
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < n_test; ++i) c.x[k][i] += c.u[k][i] * hd;
  kick_drift(e, drag::NoDrag{}, integrate::Exponential{}, fluid, kp, h, hd);
  CHECK(same_state(c, e));
}

TEST_CASE("kick on packs: 1 and 2 threads give the same bits") {
  const FluidProps fluid{};
  const KickParams kp{};
  ParticleStore a = make_store(10 * 1024 + 5, 9), b = a;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  kick_drift(a, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, 1e-3, 1e-3);
  omp_set_num_threads(2);
  kick_drift(b, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, 1e-3, 1e-3);
  omp_set_num_threads(saved);
  CHECK(same_state(a, b));
}

TEST_CASE("kick: a law without pack support (Schiller-Naumann) runs batch by batch") {
  static_assert(takes_packs_v<drag::DiFelice>);
  static_assert(!takes_packs_v<drag::SchillerNaumann>);
  const FluidProps fluid{};
  const KickParams kp{};
  const double h = 1e-3;
  ParticleStore s = make_store(n_test, 3);
  const ParticleStore ref = s;
  kick(s, drag::SchillerNaumann{}, integrate::Exponential{}, fluid, kp, h);
  const double c = 6.0 / (std::numbers::pi * kp.rho_p);
  double worst = 0.0;
  for (std::size_t i = 0; i < n_test; ++i) {
    const double d = ref.d[i];
    const double sx = ref.u_f[0][i] - ref.u[0][i], sy = ref.u_f[1][i] - ref.u[1][i], sz = ref.u_f[2][i] - ref.u[2][i];
    const double bom = drag::SchillerNaumann{}.beta(std::sqrt(sx * sx + sy * sy + sz * sz), ref.alpha_f[i], fluid.rho_f,
                                                    fluid.mu_f, d) * (c / (d * d * d));
    for (int k = 0; k < 3; ++k) {
      const double expect = integrate::exponential_update(ref.u[k][i], ref.u_f[k][i], kp.accel[k], bom, h);
      worst = std::max(worst, std::abs(s.u[k][i] - expect) / (std::abs(expect) + 1e-3));
    }
  }
  // xsimd's pow in the batch lanes against std::pow in the scalar reference: a few ulp of beta,
  // damped by h beta/m < 1 in the update: 1e-13 relative to |u| + 1 mm/s is far above that.
  CHECK(worst <= 1e-13);
}
