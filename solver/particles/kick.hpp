// The kick sweep: velocity update of every particle by drag and body forces over a time span h.
//
//   m du/dt = m a + beta(|u_f - u|) (u_f - u),   a = g (1 - rho_f/rho_p if buoyancy in quiescent fluid)
//
// The sweep is generic: it knows nothing of which drag law or integrator it runs (both are template
// parameters, chosen once outside the loop). beta is frozen at the start of the span (the integrator
// comment states the resulting error). NoDrag compiles to u += a h with no fluid arrays touched.
// The fluid at the particle comes from the store's fluid_at_p arrays when the store has them, or is a
// uniform quiescent state (u_f, alpha_f) otherwise (one-way scenes in fluid at rest).
// SIMD over particles with a scalar tail; OpenMP over blocks; each particle is independent, so the
// result does not depend on the thread count.
#pragma once

#include <cstddef>
#include <numbers>

#include <omp.h>

#include "kernels/core/simd.hpp"
#include "kernels/core/vec3.hpp"
#include "kernels/drag/drag_law.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice {

/// Fluid properties seen by the particles [SI].
struct FluidProps {
  double rho_f = 1000.0;   ///< density [kg/m^3]
  double mu_f = 1.005e-3;  ///< dynamic viscosity [Pa s]
  Vec3d u_f{};             ///< uniform fluid velocity used when the store has no fluid_at_p arrays [m/s]
  double alpha_f = 1.0;    ///< uniform fluid fraction used likewise [-]
};

/// Body acceleration and particle density shared by all particles of a kick.
struct KickParams {
  Vec3d accel{0.0, -9.81, 0.0};  ///< body acceleration [m/s^2] (gravity, reduced by buoyancy if on)
  double rho_p = 2650.0;         ///< particle density [kg/m^3]
};

/// Optional output of the kick: the momentum each particle received from the drag over the span
/// [kg m/s] (the fluid receives the opposite; the coupling deposits it), and lambda = beta h / m,
/// the drag's relaxation exponent over the span [-] (the coupling's implicit coefficient). Null
/// pointers: not computed. Both are added to what the arrays hold, so the kicks of a fluid step
/// sum into them directly.
struct DragImpulseOut {
  double* j[3] = {nullptr, nullptr, nullptr};
  double* lambda = nullptr;
};

/// Optional per-particle acceleration added to KickParams::accel [m/s^2] (the pressure-gradient
/// force -grad p / rho_p of a solved fluid). Null pointers: none.
/// drag_share (per particle, in (0, 1]; null: none): the part of the pressure-gradient force that
/// balances the drag on the fluid, (1/share - 1) times the particle's drag, is taken implicitly
/// with the drag (the coupler's a[] then holds the rest; share = alpha_f frozen over the fluid
/// step): the drag coefficient is divided by share, and the impulse written to DragImpulseOut::j
/// is the drag's own part, share times the total (lambda is the total's, the particle's
/// sensitivity to u_f). coupler.hpp says why (a lagged feedback with gain (1 - alpha_f) / alpha_f,
/// unstable in beds above solid fraction 0.5).
struct LocalAccel {
  const double* a[3] = {nullptr, nullptr, nullptr};
  const double* drag_share = nullptr;
};

/// Below this many particles a plain kick runs on one thread: starting a thread team costs more
/// than the loop (and, on a loaded machine, milliseconds).
inline constexpr std::size_t omp_threshold = 4096;

template <class Drag, class Integrator>
void kick(ParticleStore& s, const Drag& drag, const Integrator& integ, const FluidProps& fluid,
          const KickParams& kp, double h, DragImpulseOut out = {}, LocalAccel extra = {}) {
  const std::size_t n = s.size();
  double* ux = s.u[0].data();
  double* uy = s.u[1].data();
  double* uz = s.u[2].data();
  if constexpr (drag::is_null_v<Drag>) {
    // No fluid: a plain kick; nothing else is loaded.
    const double ax = kp.accel.x * h, ay = kp.accel.y * h, az = kp.accel.z * h;
    const auto body = [&](std::size_t lo, std::size_t hi) {
      for (std::size_t i = lo; i < hi; ++i) {
        ux[i] += ax;
        uy[i] += ay;
        uz[i] += az;
      }
    };
    // Branch before the pragma: an `if` clause still enters the OpenMP runtime on every call
    // (about 1.4 us, 25x the kick of one particle).
    if (n <= omp_threshold) {
      body(0, n);
      return;
    }
#pragma omp parallel
    {
      // Each thread takes one contiguous share, so its inner loop vectorises like the serial one.
      const auto nt = static_cast<std::size_t>(omp_get_num_threads());
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      body(n * t / nt, n * (t + 1) / nt);
    }
  } else {
    const double* dd = s.d.data();
    const bool local = s.fields().fluid_at_p;
    const double* ufx = local ? s.u_f[0].data() : nullptr;
    const double* ufy = local ? s.u_f[1].data() : nullptr;
    const double* ufz = local ? s.u_f[2].data() : nullptr;
    const double* af = local ? s.alpha_f.data() : nullptr;
    const double six_over_pi_rho = 6.0 / (std::numbers::pi * kp.rho_p);
    const bool want_j = out.j[0] != nullptr;
    const bool want_lambda = out.lambda != nullptr;
    const bool has_extra = extra.a[0] != nullptr;
    const double* share = extra.drag_share;
    // Blocks of whole batches per thread keep the SIMD body and a per-thread tail.
    constexpr std::size_t block = 1024;
    const std::size_t nblocks = (n + block - 1) / block;
    const auto sweep = [&](std::size_t lo, std::size_t hi) {
      simd::for_each_batch(lo, hi, [&]<class T>(std::size_t i) {
        const T d = simd::load<T>(dd, i);
        const T vfx = local ? simd::load<T>(ufx, i) : T(fluid.u_f.x);
        const T vfy = local ? simd::load<T>(ufy, i) : T(fluid.u_f.y);
        const T vfz = local ? simd::load<T>(ufz, i) : T(fluid.u_f.z);
        const T alpha = local ? simd::load<T>(af, i) : T(fluid.alpha_f);
        const T vx = simd::load<T>(ux, i), vy = simd::load<T>(uy, i), vz = simd::load<T>(uz, i);
        const T sx = vfx - vx, sy = vfy - vy, sz = vfz - vz;
        using std::sqrt; using xsimd::sqrt;
        const T slip = sqrt(sx * sx + sy * sy + sz * sz);
        const T beta = drag.beta(slip, alpha, T(fluid.rho_f), T(fluid.mu_f), d);
        const T beta_over_m = share ? beta * T(six_over_pi_rho) / (d * d * d * simd::load<T>(share, i))
                                    : beta * T(six_over_pi_rho) / (d * d * d);
        const T hx = T(h);
        const T ax = has_extra ? T(kp.accel.x) + simd::load<T>(extra.a[0], i) : T(kp.accel.x);
        const T ay = has_extra ? T(kp.accel.y) + simd::load<T>(extra.a[1], i) : T(kp.accel.y);
        const T az = has_extra ? T(kp.accel.z) + simd::load<T>(extra.a[2], i) : T(kp.accel.z);
        const T nx = integ(vx, vfx, ax, beta_over_m, hx);
        const T ny = integ(vy, vfy, ay, beta_over_m, hx);
        const T nz = integ(vz, vfz, az, beta_over_m, hx);
        if (want_j) {
          // Drag impulse = m (u_new - u) - m a h: the body forces' impulse is exactly m a h, so
          // the rest (including the drag's response to a during the span) is the drag's; with
          // drag_share the drag's own part of it is share times that (the rest is the pressure's).
          const T m = share ? simd::load<T>(share, i) * (d * d * d / T(six_over_pi_rho)) : d * d * d / T(six_over_pi_rho);
          simd::store<T>(out.j[0], i, simd::load<T>(out.j[0], i) + m * (nx - vx - ax * hx));
          simd::store<T>(out.j[1], i, simd::load<T>(out.j[1], i) + m * (ny - vy - ay * hx));
          simd::store<T>(out.j[2], i, simd::load<T>(out.j[2], i) + m * (nz - vz - az * hx));
        }
        if (want_lambda) simd::store<T>(out.lambda, i, simd::load<T>(out.lambda, i) + beta_over_m * hx);
        simd::store<T>(ux, i, nx);
        simd::store<T>(uy, i, ny);
        simd::store<T>(uz, i, nz);
      });
    };
    // One block: no OpenMP region at all (see the null-drag branch above).
    if (nblocks <= 1) {
      sweep(0, n);
      return;
    }
#pragma omp parallel for schedule(static)
    for (std::size_t b = 0; b < nblocks; ++b) sweep(b * block, std::min(n, (b + 1) * block));
  }
}

}  // namespace sluice
