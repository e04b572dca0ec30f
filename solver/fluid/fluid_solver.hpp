// The fluid phase: volume-averaged incompressible Navier-Stokes for the liquid on
// the structured grid; per time step outer iterations of SIMPLEC (under-relaxed, k-epsilon in
// every one) or PISO (none, k-epsilon once after them), transient (implicit Euler or BDF2) or
// steady (pseudo-transient march with the time step as pseudo time step).
//
// One outer iteration reads like the algorithm:
//   gradients -> momentum assembly (deferred-correction convection) -> momentum solves (u*)
//   -> pressure-correction matrix (factorised once) -> `correctors` times:
//        [from the second on: u = H(u)/a_P - (alpha V/a_P) grad p with the same momentum matrix]
//        Rhie-Chow face fluxes -> pressure-correction solve -> correct fluxes, p, u
//   -> turbulence (SIMPLEC).
// The volume fraction and its time change are frozen over the step; after the last corrector
// continuity holds on the face fluxes to the pressure solve's accuracy (round-off when direct).
// The convection scheme and the turbulence model are chosen once (std::variant alternatives
// visited around the whole outer loop); the sweeps are templates on them.
// From outside (the particles): fields().alpha (alpha_f at the new time level, before step()),
// fields().source / source_implicit (momentum source density). Units: SI.
#pragma once

#include <array>
#include <memory>
#include <variant>

#include "kernels/fluid/face_interpolation.hpp"
#include "solver/fluid/fields.hpp"
#include "solver/fluid/k_epsilon.hpp"
#include "solver/fluid/linear_solver.hpp"
#include "solver/fluid/momentum.hpp"
#include "solver/fluid/pressure_correction.hpp"
#include "solver/fluid/stencil_matrix.hpp"
#include "solver/fluid/topology.hpp"
#include "solver/fluid/turbulence.hpp"

namespace sluice {
struct StateArchive;
}

namespace sluice::fluid {

/// What one time step did (printing happens elsewhere).
struct StepReport {
  int outer_iterations = 0;
  bool converged = false;  ///< outer residuals below FluidParams::outer_tol (always for one-pass PISO)
  std::array<double, 3> momentum_residual{};  ///< normalised, first solve of the last outer iteration
  double continuity_residual = 0.0;  ///< sum |mass imbalance| / sum |face flux|, before the last correction
  double mass_imbalance = 0.0;       ///< the same after the last correction
  double max_cell_imbalance = 0.0;   ///< max over cells of |mass imbalance| after correction [kg/s]
  double turbulence_residual = 0.0;  ///< max of the k and epsilon normalised residuals (0 laminar)
  int momentum_iterations = 0;       ///< linear iterations summed over components and outer iterations
  int pressure_iterations = 0;
  int turbulence_iterations = 0;
  double pressure_solver_residual = 0.0;   ///< relative residual of the last pressure solve
  bool linear_solves_converged = true;
};

/// Wall time spent in each phase (accumulated over steps) [s].
struct PhaseTimes {
  double assembly = 0.0, momentum_solve = 0.0, pressure_factor = 0.0, pressure_solve = 0.0, correction = 0.0,
         turbulence = 0.0;
};

class FluidSolver {
 public:
  explicit FluidSolver(FluidParams params);

  [[nodiscard]] const FluidParams& params() const noexcept { return params_; }
  [[nodiscard]] const Grid& grid() const noexcept { return grid_; }
  [[nodiscard]] const Topology& topology() const noexcept { return topo_; }
  [[nodiscard]] FluidFields& fields() noexcept { return fields_; }
  [[nodiscard]] const FluidFields& fields() const noexcept { return fields_; }
  [[nodiscard]] double time() const noexcept { return time_; }
  [[nodiscard]] const Vec3d& drive_force() const noexcept { return drive_; }
  [[nodiscard]] const PhaseTimes& phase_times() const noexcept { return times_; }
  /// Outer iterations that set up (factorised) the pressure-correction operator, over the run.
  [[nodiscard]] long pressure_operator_setups() const noexcept { return operator_setups_; }
  void reset_phase_times() noexcept { times_ = {}; }
  /// The turbulence model in use (NoTurbulence or KEpsilon).
  [[nodiscard]] const std::variant<NoTurbulence, KEpsilon>& turbulence() const noexcept { return turb_; }

  /// Recomputes the face fluxes from the cell velocities by linear interpolation (call after
  /// writing an initial velocity field into fields().u).
  void initialise_fluxes();

  /// Advances by params().dt.
  StepReport step();

  /// Pseudo-transient march to the steady state: steps until the first-outer-iteration
  /// residuals of a step are below `tol` (returns the number of steps taken, or -1).
  int solve_steady(int max_steps, double tol, StepReport* last = nullptr);

  /// Cell-centred pressure gradient (Green-Gauss) of the current pressure field [Pa/m]: recomputed
  /// by this call (the outer iterations keep the gradient of the iterate before its last
  /// correction). Components beyond dim() are empty.
  const std::array<CellArray, 3>& pressure_gradient();
  /// Cell-centred velocity gradient (Green-Gauss, the boundary values of the momentum equations)
  /// of the current velocity into out: du_i/dx_d at out[3 i + d] [1/s]; entries with i or d
  /// beyond dim() are left empty. Leaves the solver's own gradient untouched.
  void velocity_gradient(std::array<CellArray, 9>& out) const;

  /// Global mass balance of the last step: sum over fluid cells of the imbalance [kg/s].
  [[nodiscard]] double net_mass_imbalance() const;

  /// The fields of the current and previous steps, the turbulence, the drive force, the
  /// step count (BDF2 history) and the phase times into / from a checkpoint (solver/checkpoint_state.cpp). load_state expects an object
  /// built from the same case; it throws CheckpointError on a missing or mis-sized entry.
  void save_state(StateArchive& a) const;
  void load_state(const StateArchive& a);

 private:
  template <class Scheme, class Turb>
  void outer_iteration(Turb& turb, const TimeCoefficients& tc, bool with_turbulence, StepReport& rep);
  template <class Turb>
  void update_turbulence(Turb& turb, const FlowView& view, StepReport& rep);
  void velocity_gradients();
  void pressure_gradient_now();
  void jacobi_velocity();
  /// What one momentum-component solve needs for itself, so that two can run at once.
  struct MomentumLane {
    StencilMatrix matrix;
    LinearSolver solver;
    int iterations = 0;
    bool converged = true;
    long assembly = -1;   ///< the momentum assembly whose neighbour coefficients `matrix` holds
  };
  /// Fills and solves momentum component i in `lane`; returns its absolute residual before the
  /// solve, and the norm of its right-hand side in norm_out.
  double solve_component(MomentumLane& lane, int i, double& norm_out);

  FluidParams params_;
  Grid grid_;
  Topology topo_;
  FluidFields fields_;
  MomentumSystem msys_;
  PressureCorrectionSystem pc_;
  long assemblies_ = 0;   ///< momentum assemblies so far
  std::array<MomentumLane, 2> lanes_;   ///< lane 0: component 0 (all, on one thread); lane 1: the others
  StencilMatrix p_matrix_;
  LinearSolver p_solver_;
  std::variant<Upwind, Central, Quick> scheme_;
  std::variant<FaceStencils<Upwind>, FaceStencils<Central>, FaceStencils<Quick>> stencils_;   ///< of scheme_
  std::variant<NoTurbulence, KEpsilon> turb_;
  std::array<CellArray, 3> grad_p_;
  std::array<CellArray, 9> grad_u_;
  std::array<CellArray, 3> u_iter_, u_jacobi_, grad_p_asm_;
  CellArray flux_iter_, imbalance_;
  Vec3d drive_;
  double time_ = 0.0;
  long steps_ = 0;
  long operator_setups_ = 0;
  PhaseTimes times_;
};

}  // namespace sluice::fluid
