// Coupler: the exchange between the particles and a solved fluid (Li, Wang & Kang 2008, eqs. 1-3).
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
// heavier than its fluid and their drag relaxes within the step. For one cell of fluid mass m_f
// holding particles of mass m_p: the particles' exact update leaves the slip times exp(-dt/tau_p),
// the explicit reaction moves the fluid by (m_p/m_f) kappa of it (kappa = 1 - exp(-dt/tau_p)), so
// the slip is multiplied by 1 - kappa - (m_p/m_f) kappa per step: unstable when
// (1 + m_p/m_f) kappa > 2 (in the stiff limit: particles heavier than the cell's fluid; dense beds
// of small particles). The explicit mode computes that factor per cell every step,
// G_c + kappa_c with G_c = sum_i w_ic m_i kappa_i / m_f,c and kappa_c the mass-weighted mean kappa_i
// (ExchangeStats::explicit_gain), and the stepper stops the run with the limit named when it
// exceeds 2. With B_c in the momentum matrix the fluid relaxes towards the particles implicitly, and
// kappa_i <= 1 keeps the particles' correction bounded for any dt / tau_p. kappa_i is the exact
// sensitivity d u_i(t+dt) / d u_f of the exponential update with beta frozen.
// The pressure-gradient force with feedback (implicit_pressure_drag): where the fluid carries the
// particles' drag, grad p holds its reaction, -alpha_f grad p ~ sum of the drags per volume, so
// -V_i grad p contains (1 - alpha_f)/alpha_f times the particle's own drag (for particles that
// move together). Taken from grad p of t^n that part lags one step behind the drag it balances:
// with dt >> tau_p the slip of step n+1 is minus (1 - alpha_f)/alpha_f times that of step n plus a
// constant, which grows for solid fractions above 0.5 (a dense bed is lifted at about its settling
// speed). The coupler therefore removes the lagged part, a_i = -grad p^n/rho_p - (1/alpha_i - 1)
// F_i^n / m_i (F_i^n the particle's mean drag over the previous fluid step), and the kick adds it
// implicitly by dividing the drag coefficient by alpha_i (kick.hpp, LocalAccel::drag_share;
// alpha_i is frozen at the step's start, so one value serves the kicks, B_c and the balance below):
// total force (1/alpha_i) F_i^{n+1} - (1/alpha_i - 1) F_i^n - V_i grad p^n, the same as -V_i grad p
// in a steady state. The drag impulse deposited and B_c hold the drag's own share (alpha_i of the
// total); the rest is pressure, whose reaction is the fluid's -alpha_f grad p term (below).
// Along periodic axes the mean pressure gradient is the drive, not the solved pressure, so the
// lagged part removed there contains no mean drag: the stabilisation's net impulse along such an
// axis, sum_i (1/alpha_i - 1)(F_i^{n+1} - F_i^n) dt, is taken back from all particles in
// proportion to their mass (correct()), which keeps the total momentum of a periodic box exact.
// Conservation: summing S_c V_c dt over cells and the particles' drag momentum over particles, with
// weights that sum to 1 per particle, gives exactly opposite totals whatever kappa is: the
// momentum exchanged is the same on both sides to round-off (ExchangeStats holds both sides).
// The pressure-gradient force is not deposited: the fluid's -alpha_f grad p term already carries
// its reaction (the usual "set II" form of the volume-averaged equations). That pairing is exact
// only in the limit: the fluid sees the pressure of t^{n+1} at the cell centres, the particles the
// gradient of t^n at their positions, so with buoyancy on the total momentum drifts at O(dt) once
// alpha_f is uneven (measured 1e-3 of the particles' momentum over 0.5 s at dt = 1 ms in a
// heterogeneous suspension: docs/validation.md).
// Added mass and lift (kick.hpp, ExtraForces; docs/physics.md): the gather also interpolates, with
// the same weights, the fluid acceleration Du_f/Dt = (u^n - u^{n-1}) / dt + (u^n . grad) u^n and
// the vorticity curl u^n, both computed per cell once per fluid step (u^n: the fluid of the
// particles' step, as for u_f). Their reaction is deposited with the drag: the kick's impulse
// J_i then holds drag, added mass and lift, X_i being the added-mass and lift part, so the exchange
// stays balanced to round-off. The implicit coefficient is unchanged in form: the particle's
// sensitivity kappa_i = 1 - exp(-lambda_i) has lambda_i = beta h / (m_i + m_A,i), and the sensitivity
// of J_i is m_i kappa_i (the added-mass impulse -m_A du moves against the drag's m_eff kappa);
// with pressure_drag it is kappa_i (share_i m_i - (1 - share_i) m_A,i) (the drag's own share of
// m_eff kappa less the added mass's), and the stabilisation's previous drag is J_i - X_i, the drag
// alone. The explicit mode's gain check keeps its drag-only estimate (added mass lowers kappa).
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

namespace sluice {
struct StateArchive;
}

namespace sluice::coupling {

/// What the exchange did over one fluid step.
struct ExchangeStats {
  std::size_t floored_cells = 0;   ///< cells whose alpha_f was clamped at the floor
  double min_alpha = 1.0;          ///< smallest alpha_f before the clamp [-]
  Vec3d to_fluid{};                ///< momentum the fluid received from the particles [kg m/s]
  Vec3d to_particles{};            ///< drag momentum the particles received from the fluid [kg m/s]
  /// Explicit reaction only (semi_implicit = false): the largest per-cell amplification of the
  /// slip, G_c + kappa_c (see "Why semi-implicit"); above 2 the explicit step is unstable.
  double explicit_gain = 0.0;
  int explicit_gain_cell = -1;     ///< the cell where it is largest (-1: none computed)
};

class Coupler {
 public:
  /// `fs`: the fluid (its grid fixes the kernel width default and the cell volumes); rho_p the
  /// particle density; buoyancy: -grad p / rho_p acts on the particles.
  /// rho_added: C_A rho_f with added mass (0: off); fields: the store's field set (its
  /// fluid_accel_at_p and vorticity_at_p say what the gather interpolates).
  Coupler(const fluid::FluidSolver& fs, const CouplingParams& params, double rho_p, bool buoyancy,
          double rho_added = 0.0, FieldSet fields = {});

  [[nodiscard]] const CouplingParams& params() const noexcept { return params_; }
  /// two_way / four_way: particles act on the fluid.
  [[nodiscard]] bool feedback() const noexcept { return params_.mode != CouplingMode::one_way; }
  [[nodiscard]] double kernel_width() const noexcept { return h_; }
  [[nodiscard]] bool buoyancy() const noexcept { return buoyancy_; }
  /// Buoyancy with feedback and implicit_pressure_drag: the drag-balancing part of the pressure
  /// force is implicit (see the file comment).
  [[nodiscard]] bool pressure_drag() const noexcept { return pressure_drag_; }

  /// t = 0: alpha_f of the initial particles at all three time levels (no spurious d alpha/dt in
  /// the first step) and the fluid at the particles.
  ExchangeStats initialise(fluid::FluidSolver& fs, ParticleStore& s);
  /// The fluid's current fields at the particles' current positions.
  void gather(fluid::FluidSolver& fs, ParticleStore& s);
  /// The particles have moved (after a drift): the weights are recomputed at the next gather or
  /// deposit, and only then (an update costs about twenty interpolations).
  void moved() noexcept {
    weights_current_ = false;
    uf_current_ = unew_current_ = false;
  }

  /// Start of a fluid step: zero the accumulated drag impulses (and, with pressure_drag, freeze
  /// the drag share at the current alpha_f and recompute the pressure-gradient acceleration).
  void begin_step(fluid::FluidSolver& fs, const ParticleStore& s);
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

  /// What the next fluid step depends on (the previous drag, the drag share, the
  /// pressure-gradient acceleration) into / from a checkpoint (solver/checkpoint_state.cpp). load_state expects an object
  /// built from the same case; it throws CheckpointError on a missing or mis-sized entry.
  void save_state(StateArchive& a) const;
  void load_state(const StateArchive& a);

 private:
  void resize(std::size_t n);
  void ensure_weights(const ParticleStore& s);
  /// accel_ = -(grad p - drive) / rho_p at the particles, less the lagged drag part (pressure_drag).
  void pressure_accel(fluid::FluidSolver& fs, const ParticleStore& s);
  /// Du_f/Dt and curl u_f per cell (those the store asks for), once per fluid step.
  void fluid_derived(const fluid::FluidSolver& fs);

  CouplingParams params_;
  double rho_p_;
  bool buoyancy_;
  bool pressure_drag_;
  double rho_added_;         ///< C_A rho_f (0: no added mass)
  bool want_accel_, want_vorticity_;
  bool extra_split_;         ///< pressure_drag with added mass or lift: X_i kept apart (x_step_)
  bool derived_current_ = false;
  int dim_;
  double h_;
  double dt_ = 0.0;
  Transfer transfer_;
  bool weights_current_ = false;
  // What the fluid changes between deposit() and correct() only (as grad_p_ and the derived
  // fields assume): the store's u_f is the fluid of t^n at the current weights since the last
  // gather (deposit takes it as u_old_at_p_ instead of interpolating the same numbers again), and
  // scratch_p_ is the fluid of t^n+1 there since correct() (the next gather copies it into u_f).
  bool uf_current_ = false, unew_current_ = false;
  // Per particle.
  std::array<std::vector<double>, 3> j_step_;   ///< drag impulse of the step
  std::vector<double> lambda_step_, kappa_m_, kappa_, volume_;
  std::array<std::vector<double>, 3> u_old_at_p_, scratch_p_;
  std::array<std::vector<double>, 3> accel_;             ///< -grad p / rho_p (buoyancy)
  std::array<std::vector<double>, 3> drag_prev_;         ///< mean drag of the last fluid step (pressure_drag) [N]
  DoubleArray share_;                                    ///< alpha_f frozen over the step (pressure_drag) [-]
  std::array<std::vector<double>, 3> x_step_;            ///< added-mass and lift impulse of the step (extra_split_)
  // Per cell.
  std::array<fluid::CellArray, 3> cell_j_;
  fluid::CellArray cell_b_, cell_vol_;
  fluid::CellArray cell_kappa_mass_;   ///< explicit reaction with pressure_drag: sum w m kappa (gain check)
  std::array<fluid::CellArray, 3> cell_dudt_, cell_omega_;   ///< Du_f/Dt, curl u_f (added mass, lift)
  std::array<fluid::CellArray, 9> grad_u_;                   ///< du_i/dx_d at [3 i + d]
  /// The fluid's pressure gradient of the current fluid step (null: not computed since the step).
  const std::array<fluid::CellArray, 3>* grad_p_ = nullptr;
};

}  // namespace sluice::coupling
