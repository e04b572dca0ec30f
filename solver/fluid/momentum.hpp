// Assembly of the momentum equations (eq. 2) of one SIMPLEC outer iteration, finite volumes:
//
//   rho V (c0 alpha u - c1' ...)/dt + sum_f F_f u_f - sum_f alpha_f mu_f A_f (u_N - u_P)/d_PN
//     = -alpha_P V grad p + alpha_P rho g V + alpha_P f_drive V + S V
//       + sum_f alpha_f mu_f A_f ((grad u)^T n)_f                 (transpose part of tau, explicit)
//
// with F_f the face mass flux (Rhie-Chow, pressure_correction.hpp), mu_f = mu + mu_t.
// Convection: first-order upwind in the matrix plus F (u_f^HO - u_f^UW) as a deferred correction
// (Scheme::face_value: central or QUICK), so the matrix stays an M-matrix. Time: implicit Euler
// or BDF2 in the conservative form d(alpha rho u)/dt (TimeCoefficients).
// Laminar no-slip walls and inlets use the one-sided quadratic wall gradient through the wall
// value, the first and the second cell (exact for the parabolic Poiseuille profile); its part in
// u_P is implicit, its part in the second cell deferred. With a turbulence model walls use the
// model's wall viscosity (wall functions) instead. Symmetry: zero normal velocity, zero
// tangential stress. Outflow: zero gradient. Pressure outlet: zero gradient out, zero velocity
// brought in where the flow turns back. The transpose part of the stress is taken on interior,
// inlet and outlet faces (zero at no-slip walls and symmetry planes). Momentum under-relaxation (Patankar) is applied to
// the diagonal. Solid cells get identity rows (u = 0).
// Units: coefficients a [kg/s], b [N].
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include "kernels/fluid/face_interpolation.hpp"
#include "solver/fluid/face_stencils.hpp"
#include "solver/fluid/flow_view.hpp"
#include "solver/fluid/stencil_matrix.hpp"

namespace sluice::fluid {

/// Coefficients of the momentum equations: a_p[i] u_i,P - sum_s a_nb[s] u_i,nb(s) = b[i].
struct MomentumSystem {
  std::vector<double> a_nb;                ///< [c * slots + s], >= 0
  std::array<CellArray, 3> a_p;            ///< diagonal per component, under-relaxed
  std::array<CellArray, 3> inv_a_p;        ///< 1 / a_p (the flux and velocity sweeps multiply)
  std::array<CellArray, 3> b;              ///< right-hand side per component
  CellArray a_t;                           ///< transient coefficient c0 rho alpha V / dt
  CellArray sum_nb;                        ///< sum of a_nb over the cell's slots
  // Per interior face (global face id), seen from its low cell: alpha_f mu_f A / d, the deferred
  // correction F (u_f - u_up) and the transpose stress, per component.
  CellArray face_diff;
  std::array<CellArray, 3> face_corr, face_stress;

  MomentumSystem(const Grid& g, const Topology& t) {
    const auto n = static_cast<std::size_t>(g.cells());
    a_nb.assign(n * t.slots(), 0.0);
    for (int d = 0; d < g.dim(); ++d) {
      a_p[d].assign(n, 1.0);
      inv_a_p[d].assign(n, 1.0);
      b[d].assign(n, 0.0);
    }
    a_t.assign(n, 0.0);
    sum_nb.assign(n, 0.0);
    const auto nf = static_cast<std::size_t>(g.total_faces());
    face_diff.assign(nf, 0.0);
    for (int d = 0; d < g.dim(); ++d) {
      face_corr[d].assign(nf, 0.0);
      face_stress[d].assign(nf, 0.0);
    }
  }
};

/// Fills `sys` for every cell (fs: the convective stencils of Scheme on this grid) (OpenMP over cells; each cell writes only its own row).
template <class Scheme, class Turb>
void assemble_momentum(const FlowView& v, const FaceStencils<Scheme>& fs, const Turb& turb, MomentumSystem& sys) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const FluidParams& p = v.p;
  const FluidFields& f = v.f;
  const int n = g.cells(), ns = t.slots(), dim = g.dim();
  const double rho = p.rho, mu = p.mu, inv_relax = 1.0 / p.relax_u;
  const TimeCoefficients tc = v.tc;
  const double inv_dt = 1.0 / tc.dt;

  // Interior faces, each once as the high face (odd slot) of its low cell.
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    if (t.solid(c)) continue;
    const double mu_p = mu + turb.mu_t(c), al = f.alpha[c];
    for (int s = 1; s < ns; s += 2) {
      const int nb = t.neighbour(c, s);
      if (nb < 0) continue;
      const int d = s / 2, fi = t.face(c, s);
      const double fo = f.flux[fi];   // out of c
      const double w = t.weight(g, c, s);
      const double mu_f = w * mu_p + (1.0 - w) * (mu + turb.mu_t(nb));
      const double al_f = w * al + (1.0 - w) * f.alpha[nb];
      sys.face_diff[fi] = al_f * mu_f * t.area_over_distance(c, s);
      if constexpr (Scheme::deferred) {
        const auto& o = fs.at(c, s, fo >= 0.0);
        const int up = fo >= 0.0 ? c : nb, down = fo >= 0.0 ? nb : c;
        for (int i = 0; i < dim; ++i) {
          const CellArray& u = f.u[i];
          const double phi_u = u[up];
          sys.face_corr[i][fi] = fo * (Scheme::face_value(o.w, o.uu >= 0 ? u[o.uu] : phi_u, phi_u, u[down]) - phi_u);
        }
      }
      // Transpose part of the stress, alpha_f mu_f (d u_d / d x_i)_f A (along +d).
      const double area = g.area(c, d);
      for (int i = 0; i < dim; ++i) {
        const CellArray& gu = v.grad_u[3 * d + i];
        sys.face_stress[i][fi] = al_f * mu_f * area * (w * gu[c] + (1.0 - w) * gu[nb]);
      }
    }
  }

#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    if (t.solid(c)) {
      for (int s = 0; s < ns; ++s) sys.a_nb[c * ns + s] = 0.0;
      for (int i = 0; i < dim; ++i) {
        sys.a_p[i][c] = 1.0;
        sys.inv_a_p[i][c] = 1.0;
        sys.b[i][c] = 0.0;
      }
      sys.a_t[c] = 0.0;
      sys.sum_nb[c] = 0.0;
      continue;
    }
    const double vol = g.volume(c), al = f.alpha[c];
    const double mu_p = mu + turb.mu_t(c);
    double ap = 0.0, sum_nb = 0.0;
    std::array<double, 3> ap_extra{0, 0, 0}, b{0, 0, 0};

    for (int s = 0; s < ns; ++s) {
      const int d = s / 2;
      const double sign = (s & 1) ? 1.0 : -1.0;
      const double area = g.area(c, d);
      const double fo = sign * f.flux[t.face(c, s)];   // outward mass flux
      const int nb = t.neighbour(c, s);
      if (nb >= 0) {
        const int fi = t.face(c, s);
        const double diff = sys.face_diff[fi];
        const double a = diff + std::max(-fo, 0.0);
        sys.a_nb[c * ns + s] = a;
        sum_nb += a;
        ap += diff + std::max(fo, 0.0);
        for (int i = 0; i < dim; ++i) {
          if constexpr (Scheme::deferred) b[i] -= sign * sys.face_corr[i][fi];   // fo (u_f - u_up)
          b[i] += sign * sys.face_stress[i][fi];
        }
        continue;
      }
      sys.a_nb[c * ns + s] = 0.0;
      const BoundaryFace& bf = t.boundary_faces()[t.boundary_of_face(t.face(c, s))];
      const double h1 = t.distance(g, c, s);
      switch (bf.kind) {
        case BoundaryKind::wall:
        case BoundaryKind::inlet: {
          const int n2 = t.neighbour(c, s ^ 1);
          const bool quadratic = n2 >= 0 && (bf.kind == BoundaryKind::inlet || !Turb::active);
          if (quadratic) {
            // u'(wall) = cP (u_P - u_b) - cN (u_N2 - u_b), exact for quadratics.
            const double h2 = h1 + t.distance(g, c, s ^ 1);
            const double cp = h2 / (h1 * (h2 - h1)), cn = h1 / (h2 * (h2 - h1));
            const double k = al * mu_p * area;
            ap += k * cp;
            for (int i = 0; i < dim; ++i) b[i] += k * cp * bf.u[i] + k * cn * (f.u[i][n2] - bf.u[i]);
          } else {
            const double mu_w = bf.kind == BoundaryKind::wall ? turb.wall_viscosity(c, mu, h1) : mu_p;
            const double k = al * mu_w * t.area_over_distance(c, s);
            ap += k;
            for (int i = 0; i < dim; ++i) b[i] += k * bf.u[i];
          }
          const double in = std::max(-fo, 0.0);
          ap += std::max(fo, 0.0);
          for (int i = 0; i < dim; ++i) b[i] += in * bf.u[i];
          // Transpose stress through an inlet (d u_d / d x_i of the profile, the cell's value);
          // at a no-slip wall it vanishes (u_d = 0 along the wall, d u_d / d x_d = 0 by continuity).
          if (bf.kind == BoundaryKind::inlet)
            for (int i = 0; i < dim; ++i) b[i] += sign * al * mu_p * area * v.grad_u[3 * d + i][c];
          break;
        }
        case BoundaryKind::outflow:
        case BoundaryKind::pressure_outlet:
          ap += std::max(fo, 0.0);
          // Outflow: backflow brings in the cell's own velocity (zero gradient), explicitly;
          // pressure outlet: zero velocity (no term).
          if (bf.kind == BoundaryKind::outflow)
            for (int i = 0; i < dim; ++i) b[i] += std::max(-fo, 0.0) * f.u[i][c];
          // Zero normal gradient leaves the transpose stress (d u_d / d x_i, the cell's value):
          // without it the last column of a developed channel sees the unbalanced stress of its
          // inner face and turns the flow towards the walls.
          for (int i = 0; i < dim; ++i) b[i] += sign * al * mu_p * area * v.grad_u[3 * d + i][c];
          break;
        case BoundaryKind::symmetry:
          ap_extra[d] += al * mu_p * t.area_over_distance(c, s);   // u_d = 0 on the plane; no tangential stress
          break;
        default: break;
      }
    }

    const double at = tc.c0 * rho * al * vol * inv_dt;
    ap += at + f.source_implicit[c] * vol;
    for (int i = 0; i < dim; ++i) {
      double bi = b[i];
      bi -= rho * vol * (tc.c1 * f.alpha_old[c] * f.u_old[i][c] + tc.c2 * f.alpha_old2[c] * f.u_old2[i][c]) * inv_dt;
      bi += vol * (f.source[i][c] + al * (rho * p.gravity[i] + v.drive[i] - v.grad_p[i][c]));
      const double a = ap + ap_extra[i];
      const double a_relaxed = a * inv_relax;
      sys.a_p[i][c] = a_relaxed;
      sys.inv_a_p[i][c] = 1.0 / a_relaxed;
      sys.b[i][c] = bi + (a_relaxed - a) * f.u[i][c];
    }
    sys.a_t[c] = at;
    sys.sum_nb[c] = sum_nb;
  }
}

/// Writes the matrix of component i into `m` (parallel over rows). The components share their
/// neighbour coefficients: with diagonal_only, `m` holds another component's matrix of the same
/// assembly and only the diagonal is written.
inline void fill_momentum_matrix(const Grid& g, const Topology& t, const MomentumSystem& sys, int i,
                                 StencilMatrix& m, bool diagonal_only = false) {
  const int n = g.cells(), ns = t.slots();
  if (diagonal_only) {
#pragma omp parallel for schedule(static)
    for (int c = 0; c < n; ++c) m.set_diagonal(c, sys.a_p[i][c]);
    return;
  }
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    m.clear_row(c);
    m.add_diagonal(c, sys.a_p[i][c]);
    for (int s = 0; s < ns; ++s)
      if (t.neighbour(c, s) >= 0) m.add_neighbour(c, s, -sys.a_nb[c * ns + s]);
  }
}

}  // namespace sluice::fluid
