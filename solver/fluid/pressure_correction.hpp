// SIMPLEC pressure-velocity coupling on the collocated grid (Van Doormaal & Raithby 1984),
// with Rhie-Chow momentum interpolation of the face fluxes (Rhie & Chow 1983) including the
// transient (Choi 1999) and under-relaxation (Majumdar 1988) corrections, which make the
// converged fluxes independent of the time step and of the relaxation factor.
//
//   face velocity   U_f = avg(u*) - D_f [ (p_N - p_P)/d_PN - avg(dp/dx_d) ]
//                         + avg(a_t/a_P) (U_f^n - avg(u^n)) + (1 - r_u) (U_f^k - avg(u^k)),
//                   D_f = avg(alpha V / a_P),   F_f = rho alpha_f A U_f
//   correction      F'_f = -rho alpha_f A dC_f (p'_N - p'_P)/d_PN,  dC = alpha V / (a_P - sum a_nb)
//   continuity      sum_f (F*_f + F'_f) + rho V (c0 alpha + c1 alpha^n + c2 alpha^{n-1}) / dt = 0
// The d(alpha_f)/dt term is what lets a moving particle cloud displace fluid (continuity: Li,
// Wang & Kang 2008, eq. 1).
// Boundary fluxes are fixed before the pressure solve (walls, inlets, symmetry; zero-gradient
// outflow scaled so that the outflow balances the inflow and the storage), except at a pressure
// outlet: there the face flux is Rhie-Chow's with the fixed face pressure p_b,
//   U_b = u_P - D_P [ (p_b - p_P)/h - dp/dx_P ] + (transient, relaxation as inside),
// and it is corrected with p'_b = 0 (one diagonal term rho alpha_P A dC_P / h), so any net
// V d(alpha_f)/dt leaves through the outlet within the same solve. Without a pressure outlet one
// reference cell gets its diagonal doubled to fix the pressure level. Either way the matrix is
// symmetric positive definite. Solid cells: identity rows.
// Kept operator: dC and the face coefficients (with the matrix and its factorisation) may be kept
// from an earlier outer iteration while the current ones stay within a relative tolerance of them
// ([fluid.solver] pressure_matrix_tolerance). Any positive dC makes the correction a projection
// onto continuity, so mass stays conserved exactly; the pressure and velocity corrections of one
// corrector scale with dC_kept / dC, so only the splitting error of PISO changes, and a converged
// SIMPLEC solution (zero correction) does not.
// References: J. P. Van Doormaal & G. D. Raithby, Numer. Heat Transfer 7 (1984) 147-163;
// C. M. Rhie & W. L. Chow, AIAA J. 21 (1983) 1525-1532; S. K. Choi, Numer. Heat Transfer B 36
// (1999) 545-550; S. Majumdar, Numer. Heat Transfer 13 (1988) 125-132.
// Units: flux [kg/s], p [Pa], dC [m^2 s/kg * m] (velocity per pressure gradient).
#pragma once

#include <Eigen/Core>

#include "solver/fluid/momentum.hpp"

namespace sluice::fluid {

struct PressureCorrectionSystem {
  /// The operator in use (from the outer iteration that last set it up, see
  /// assemble_pressure_correction): SIMPLEC coefficient alpha V / (a_P - sum a_nb) per component,
  /// and the face coefficients [c * slots + s] rho alpha_f A dC_f / d_PN of the matrix.
  std::array<CellArray, 3> d_c;
  std::vector<double> coef;
  bool set = false;   ///< whether d_c, coef and the matrix hold an operator
  /// alpha_f when the operator in use was set up (alpha_valid: known; not after a restart), for
  /// a bound on how far the face coefficients can have moved without computing them.
  CellArray alpha_set;
  bool alpha_valid = false;
  /// The current iteration's coefficients, compared with the ones in use.
  std::array<CellArray, 3> d_c_now;
  std::vector<double> coef_now;
  Eigen::VectorXd rhs, p_corr;
  std::array<CellArray, 3> grad_corr;

  PressureCorrectionSystem(const Grid& g, const Topology& t);
};

/// Rhie-Chow fluxes of the interior faces and the fixed boundary fluxes, from the predicted
/// velocity f.u (u*). `u_iter`, `flux_iter`: velocity and fluxes at the start of the outer
/// iteration (for the relaxation correction). Writes f.flux.
void predict_fluxes(const FlowView& v, const MomentumSystem& sys, const std::array<CellArray, 3>& u_iter,
                    const CellArray& flux_iter, CellArray& flux);

/// Cell mass imbalance r_c = sum_f F_out + rho V dalpha/dt [kg/s]; returns sum |r_c|.
double mass_imbalance(const FlowView& v, const CellArray& flux, CellArray& r);

/// Computes the pressure-correction coefficients of this outer iteration (they depend on the
/// momentum coefficients only, so every corrector of the iteration shares them). If no operator is
/// set, or `tolerance` is 0, or any coefficient differs from the one in use by more than
/// `tolerance` relative to it, they become the operator: the matrix is filled and true returned
/// (the caller refactorises). Otherwise the operator in use is kept and false returned. Any
/// positive coefficients give an exact projection: the corrected fluxes satisfy continuity to the
/// accuracy of the pressure solve with the operator in use; only how far one corrector goes
/// towards the converged pressure depends on them, and a converged solution not at all.
bool assemble_pressure_correction(const FlowView& v, const MomentumSystem& sys, PressureCorrectionSystem& pc,
                                  StencilMatrix& m, double tolerance);

/// The matrix of the operator in use (pc.coef): diagonal the sum of a row's face coefficients
/// (doubled in the reference cell), off-diagonals their negatives; identity rows in solid cells.
void fill_pressure_matrix(const Topology& t, const PressureCorrectionSystem& pc, StencilMatrix& m);

/// Right-hand side of the pressure correction, -r_c (0 in solid cells).
void pressure_correction_rhs(const Topology& t, const CellArray& imbalance, PressureCorrectionSystem& pc);

/// Boundary value of pressure on a boundary face: the fixed value at a pressure outlet, else
/// linear extrapolation from the cell and its opposite neighbour (zero gradient where that
/// neighbour is missing).
double pressure_boundary_value(const Grid& g, const Topology& t, const double* p, const BoundaryFace& bf);
/// The same for the pressure correction (zero at a pressure outlet).
double correction_boundary_value(const Grid& g, const Topology& t, const double* pp, const BoundaryFace& bf);

/// Applies the correction: fluxes, pressure (relaxed by relax_p) and cell velocities.
void correct(const FlowView& v, PressureCorrectionSystem& pc, FluidFields& f);

}  // namespace sluice::fluid
