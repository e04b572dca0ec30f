// Standard k-epsilon turbulence model with standard wall functions, each equation weighted by
// alpha_f like eq. (2) of Li, Wang & Kang 2008 (laws in kernels/fluid/k_epsilon_model.hpp):
//
//   d(alpha rho k)/dt + div(alpha rho u k) = div(alpha (mu + mu_t/sigma_k) grad k) + alpha (P_k - rho eps)
//   d(alpha rho eps)/dt + div(alpha rho u eps) = div(alpha (mu + mu_t/sigma_eps) grad eps)
//                                               + alpha (C_1 P_k - C_2 rho eps) eps / k
//   P_k = mu_t 2 S:S,  mu_t = rho C_mu k^2 / eps
// Convection (FluidParams::turbulence_convection): first-order upwind in the matrix, plus, with
// Van Leer's TVD scheme (kernels/fluid/van_leer.hpp), the deferred correction F (phi_f - phi_u)
// on the right-hand side; next to an inlet the inlet face value is the far-upwind node of the
// first face (where a step's shear layer starts). Why k and eps stay positive: with the sinks
// linearised into the diagonal and the production kept explicit and non-negative, the upwind
// matrix is an M-matrix and every other part of the right-hand side is non-negative. The TVD
// face value lies between the two cells of its face, so the correction is bounded, but it is
// lagged and may be negative;
// a cell's total correction is therefore limited to keep its right-hand side non-negative (it
// acts only where a sharp front would otherwise undershoot, falling back towards upwind there),
// so the solution of each solve is non-negative. Both fields are floored after each solve as well.
// Walls: zero flux of k; in a wall cell P_k and eps come from the log law (wall functions, the
// cell-averaged values over its wall faces) and eps is imposed. Inlet: Dirichlet k, eps from the
// turbulence intensity and length scale, with the face's or the side's mean speed
// (InletParams::k_from, set in topology.cpp). Outflow: zero gradient. Pressure outlet: zero
// gradient out, the interior initial k and eps brought in by backflow. Symmetry: zero flux.
// Units: k [m^2/s^2], eps [m^2/s^3], mu_t [Pa s].
#pragma once

#include <array>
#include <memory>
#include <variant>
#include <vector>

#include "kernels/fluid/face_interpolation.hpp"
#include "kernels/fluid/k_epsilon_model.hpp"
#include "kernels/fluid/van_leer.hpp"
#include "solver/fluid/face_stencils.hpp"
#include "solver/fluid/flow_view.hpp"
#include "solver/fluid/linear_solver.hpp"
#include "solver/fluid/stencil_matrix.hpp"

namespace sluice {
struct StateArchive;
}

namespace sluice::fluid {

struct TurbulenceReport {
  double residual = 0.0;   ///< max of the normalised k and eps residuals
  int iterations = 0;
  bool converged = true;
};

class KEpsilon {
 public:
  static constexpr std::string_view name = "k_epsilon";
  static constexpr bool active = true;

  KEpsilon(const Grid& g, const Topology& t, const FluidParams& p);
  KEpsilon(KEpsilon&&) noexcept;
  KEpsilon& operator=(KEpsilon&&) noexcept;
  ~KEpsilon();

  [[nodiscard]] double mu_t(int c) const noexcept { return mu_t_[c]; }
  /// Wall-function effective viscosity tau_w y / U_P of cell c at wall distance y [Pa s].
  [[nodiscard]] double wall_viscosity(int c, double mu, double y) const noexcept {
    return fluid::wall_viscosity(consts_, rho_, mu, k_[c], y, y_lam_);
  }
  /// Advances k and eps by one outer iteration with the current velocity and fluxes.
  TurbulenceReport update(const FlowView& v);

  [[nodiscard]] const CellArray& k() const noexcept { return k_; }
  [[nodiscard]] const CellArray& epsilon() const noexcept { return eps_; }
  [[nodiscard]] const CellArray& eddy_viscosity() const noexcept { return mu_t_; }
  [[nodiscard]] CellArray& k() noexcept { return k_; }
  [[nodiscard]] CellArray& epsilon() noexcept { return eps_; }
  /// Saves k, eps as the old time level (called at the start of each time step).
  void begin_step();
  void refresh_eddy_viscosity();
  [[nodiscard]] const KEpsilonConstants& constants() const noexcept { return consts_; }
  /// k, epsilon, mu_t and the old levels into / from a checkpoint (solver/checkpoint_state.cpp). load_state expects an object
  /// built from the same case; it throws CheckpointError on a missing or mis-sized entry.
  void save_state(StateArchive& a) const;
  void load_state(const StateArchive& a);

 private:
  /// Diffusion coefficients and deferred corrections of both equations on the interior faces.
  template <class Scheme>
  void face_pass(const FlowView& v, const FaceStencils<Scheme>& fs);
  /// Fills the matrix and b_ of equation eq (0: k, 1: eps) for every cell from the face pass.
  template <class Scheme>
  void assemble(const FlowView& v, int eq);

  KEpsilonConstants consts_{};
  std::variant<Upwind, VanLeer> convection_;
  std::variant<FaceStencils<Upwind>, FaceStencils<VanLeer>> stencils_;   ///< of convection_
  double rho_, y_lam_;
  CellArray k_, eps_, k_old_, eps_old_, mu_t_, production_, wall_eps_;
  std::vector<std::uint8_t> wall_cell_;
  std::array<std::unique_ptr<StencilMatrix>, 2> m_;   ///< k, eps
  /// Per face (by global face id), k and eps: alpha_f Gamma_f A_f / d_f, and F (phi_f - phi_u) with
  /// F the flux out of the face's low cell.
  std::array<std::vector<double>, 2> diff_, corr_;
  std::unique_ptr<LinearSolver> solver_;
  LinearSolverParams lp_;
  CellArray b_;
};

}  // namespace sluice::fluid
