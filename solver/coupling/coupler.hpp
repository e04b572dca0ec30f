// Coupler: the exchange between the particles and a solved fluid (PHYSICS.md eqs. 1-3, issue 4).
//
// Per fluid step of length dt (the stepper runs `substeps` particle steps inside it):
//   gather   u_f, alpha_f (and -grad p / rho_p when buoyancy is on, with the mean gradient
//            -drive_force of periodic axes included) interpolated to the particle
//            centres with the tent-kernel weights of coupling::Transfer, from the fluid at t^n;
//   kicks    the particles' drag impulses J_i and relaxation exponents lambda_i = beta h / m are
//            accumulated over the step (one_way: nothing is accumulated or allocated);
//   deposit  alpha_f^{n+1} = 1 - sum_i w_ic V_i / V_c (clamped at alpha_floor, the clamp counted),
//            and the drag reaction as the momentum source of eq. (2),
//              S_c = -sum_i w_ic J_i / (V_c dt) - B_c (u_c^{n+1} - u_c^n),
//              B_c = sum_i w_ic m_i kappa_i / (V_c dt),   kappa_i = 1 - exp(-sum lambda_i),
//            i.e. FluidFields::source = -J_c/(V_c dt) + B_c u_c^n, source_implicit = B_c;
//   fluid    the SIMPLEC step with that alpha and source (d alpha/dt enters its pressure
//            correction);
//   correct  every particle receives the other half of the implicit term,
//              u_i += kappa_i (u_f^{n+1}(x_i) - u_f^n(x_i)),
//            interpolated with the same weights.
// Why semi-implicit: an explicit reaction -J/(V dt) overshoots when the particles in a cell are
// heavier than its fluid and their drag relaxes within the step (mass loading times
// (1 - exp(-dt/tau_p)) above 2 is unstable: dense beds of small particles). With B_c in the
// momentum matrix the fluid relaxes towards the particles implicitly, and kappa_i <= 1 keeps the
// particles' correction bounded for any dt / tau_p. kappa_i is the exact sensitivity
// d u_i(t+dt) / d u_f of the exponential update with beta frozen.
// Conservation: summing S_c V_c dt over cells and the particles' drag momentum over particles, with
// weights that sum to 1 per particle, gives exactly opposite totals whatever kappa is: the
// momentum exchanged is the same on both sides to round-off (ExchangeStats holds both sides).
// The pressure-gradient force is not deposited: the fluid's -alpha_f grad p term already carries
// its reaction (the usual "set II" form of the volume-averaged equations). That pairing is exact
// only in the limit: the fluid sees the pressure of t^{n+1} at the cell centres, the particles the
// gradient of t^n at their positions, so with buoyancy on the total momentum drifts at O(dt) once
// alpha_f is uneven (measured 1e-3 of the particles' momentum over 0.5 s at dt = 1 ms in a
// heterogeneous suspension: docs/validation.md).
// Units: SI.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

#include "kernels/core/vec3.hpp"
#include "solver/coupling/transfer.hpp"
#include "solver/fluid/fluid_solver.hpp"
#include "solver/io/case_params.hpp"
#include "solver/particles/kick.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice::coupling {

/// What the exchange did over one fluid step.
struct ExchangeStats {
  std::size_t floored_cells = 0;   ///< cells whose alpha_f was clamped at the floor
  double min_alpha = 1.0;          ///< smallest alpha_f before the clamp [-]
  Vec3d to_fluid{};                ///< momentum the fluid received from the particles [kg m/s]
  Vec3d to_particles{};            ///< drag momentum the particles received from the fluid [kg m/s]
};

class Coupler {
 public:
  /// `fs`: the fluid (its grid fixes the kernel width default and the cell volumes); rho_p the
  /// particle density; buoyancy: -grad p / rho_p acts on the particles.
  Coupler(const fluid::FluidSolver& fs, const CouplingParams& params, double rho_p, bool buoyancy);

  [[nodiscard]] const CouplingParams& params() const noexcept { return params_; }
  /// two_way / four_way: particles act on the fluid.
  [[nodiscard]] bool feedback() const noexcept { return params_.mode != CouplingMode::one_way; }
  [[nodiscard]] double kernel_width() const noexcept { return h_; }
  [[nodiscard]] bool buoyancy() const noexcept { return buoyancy_; }

  /// t = 0: alpha_f of the initial particles at all three time levels (no spurious d alpha/dt in
  /// the first step) and the fluid at the particles.
  ExchangeStats initialise(fluid::FluidSolver& fs, ParticleStore& s);
  /// The fluid's current fields at the particles' current positions.
  void gather(fluid::FluidSolver& fs, ParticleStore& s);
  /// The particles have moved (after a drift): the weights are recomputed at the next gather or
  /// deposit, and only then (an update costs about twenty interpolations).
  void moved() noexcept { weights_current_ = false; }

  /// Start of a fluid step: zero the accumulated drag impulses.
  void begin_step();
  /// The step's totals, which the kicks add their drag impulse and lambda to (all null for one_way).
  [[nodiscard]] DragImpulseOut kick_out() noexcept;
  /// The per-particle pressure-gradient acceleration (null without buoyancy).
  [[nodiscard]] LocalAccel local_accel() const noexcept;

  /// End of the particle steps: alpha_f^{n+1} and the drag source into fs.fields() (feedback only).
  ExchangeStats deposit(fluid::FluidSolver& fs, const ParticleStore& s);
  /// After the fluid step: the particles' share of the implicit term; fills the two momentum totals.
  void correct(const fluid::FluidSolver& fs, ParticleStore& s, ExchangeStats& st);

  /// Bytes held (weights and per-particle and per-cell work arrays).
  [[nodiscard]] std::size_t bytes() const noexcept;
  /// Names of the arrays allocated (for the "off costs nothing" checks).
  [[nodiscard]] std::vector<std::string> array_names() const;

 private:
  void resize(std::size_t n);
  void ensure_weights(const ParticleStore& s);

  CouplingParams params_;
  double rho_p_;
  bool buoyancy_;
  int dim_;
  double h_;
  double dt_ = 0.0;
  Transfer transfer_;
  bool weights_current_ = false;
  // Per particle.
  std::array<std::vector<double>, 3> j_step_;   ///< drag impulse of the step
  std::vector<double> lambda_step_, kappa_m_, kappa_, volume_;
  std::array<std::vector<double>, 3> u_old_at_p_, scratch_p_;
  std::array<std::vector<double>, 3> accel_;             ///< -grad p / rho_p (buoyancy)
  // Per cell.
  std::array<fluid::CellArray, 3> cell_j_, u_old_;
  fluid::CellArray cell_b_, cell_vol_;
};

}  // namespace sluice::coupling
