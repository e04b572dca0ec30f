// SIMPLEC pressure correction with Rhie-Chow interpolation (see pressure_correction.hpp).
#include "solver/fluid/pressure_correction.hpp"

#include <cmath>

#include "solver/fluid/gradient.hpp"
#include "solver/fluid/ordered_sum.hpp"

namespace sluice::fluid {

PressureCorrectionSystem::PressureCorrectionSystem(const Grid& g, const Topology& t) {
  const auto n = static_cast<std::size_t>(g.cells());
  for (int d = 0; d < g.dim(); ++d) {
    d_c[d].assign(n, 0.0);
    d_c_now[d].assign(n, 0.0);
    grad_corr[d].assign(n, 0.0);
  }
  coef.assign(n * t.slots(), 0.0);
  coef_now.assign(n * t.slots(), 0.0);
  rhs.setZero(g.cells());
  p_corr.setZero(g.cells());
}

namespace {

double extrapolated(const Grid& g, const Topology& t, const double* p, const BoundaryFace& bf) {
  const int c = bf.cell, s = bf.slot;
  const int n2 = t.neighbour(c, s ^ 1);
  if (n2 < 0) return p[c];
  return p[c] + (p[c] - p[n2]) * t.distance(g, c, s) / t.distance(g, c, s ^ 1);
}

}  // namespace

double pressure_boundary_value(const Grid& g, const Topology& t, const double* p, const BoundaryFace& bf) {
  return bf.kind == BoundaryKind::pressure_outlet ? bf.p : extrapolated(g, t, p, bf);
}

double correction_boundary_value(const Grid& g, const Topology& t, const double* pp, const BoundaryFace& bf) {
  return bf.kind == BoundaryKind::pressure_outlet ? 0.0 : extrapolated(g, t, pp, bf);
}

void predict_fluxes(const FlowView& v, const MomentumSystem& sys, const std::array<CellArray, 3>& u_iter,
                    const CellArray& flux_iter, CellArray& flux) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const FluidFields& f = v.f;
  const int n = g.cells(), ns = t.slots();
  const double rho = v.p.rho, r_u = v.p.relax_u;

  // Interior faces, each visited once as the high face of its low cell.
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    for (int s = 1; s < ns; s += 2) {
      const int nb = t.neighbour(c, s);
      if (nb < 0) continue;
      const int d = s / 2, fi = t.face(c, s);
      const double w = t.weight(g, c, s), inv_dist = t.inv_distance(g, c, s), area = g.area(c, d);
      auto avg = [&](const CellArray& a) { return w * a[c] + (1.0 - w) * a[nb]; };
      const double ia_c = sys.inv_a_p[d][c], ia_n = sys.inv_a_p[d][nb];
      const double dp_c = f.alpha[c] * g.volume(c) * ia_c;
      const double dp_n = f.alpha[nb] * g.volume(nb) * ia_n;
      const double d_f = w * dp_c + (1.0 - w) * dp_n;
      const double al_f = avg(f.alpha);
      double u_f = avg(f.u[d]) - d_f * ((f.p[nb] - f.p[c]) * inv_dist - avg(v.grad_p[d]));
      // Transient correction: keeps the flux history of the previous time level.
      const double tau = w * sys.a_t[c] * ia_c + (1.0 - w) * sys.a_t[nb] * ia_n;
      const double al_old = w * f.alpha_old[c] + (1.0 - w) * f.alpha_old[nb];
      const double u_old_face = f.flux_old[fi] / (rho * al_old * area);
      u_f += tau * (u_old_face - avg(f.u_old[d]));
      // Relaxation correction: keeps the flux history of the previous outer iteration (none
      // without under-relaxation, PISO's case).
      if (r_u != 1.0) {
        const double u_iter_face = flux_iter[fi] / (rho * al_f * area);
        u_f += (1.0 - r_u) * (u_iter_face - avg(u_iter[d]));
      }
      flux[fi] = rho * al_f * area * u_f;
    }
  }

  // Boundary faces: prescribed, or zero-gradient outflow to be balanced globally.
  const auto& bfs = t.boundary_faces();
  const int nb_faces = static_cast<int>(bfs.size());
  double inflow = 0.0, outflow = 0.0, out_area = 0.0;
  for (int k = 0; k < nb_faces; ++k) {
    const BoundaryFace& bf = bfs[k];
    const int c = bf.cell, d = bf.slot / 2;
    const double sign = (bf.slot & 1) ? 1.0 : -1.0;
    const double area = g.area(c, d);
    const int fi = t.face(c, bf.slot);
    double fo = 0.0;   // outward
    switch (bf.kind) {
      case BoundaryKind::wall:
      case BoundaryKind::inlet: fo = sign * rho * f.alpha[c] * area * bf.u[d]; inflow -= fo; break;
      case BoundaryKind::outflow:
        fo = std::max(sign * rho * f.alpha[c] * area * f.u[d][c], 0.0);
        outflow += fo;
        out_area += area;
        break;
      case BoundaryKind::pressure_outlet: {
        // Rhie-Chow with the fixed face pressure, signed along +d like the interior faces.
        const double h = t.distance(g, c, bf.slot), al = f.alpha[c];
        const double dp_face = sign * (bf.p - f.p[c]) / h;
        double u_f = f.u[d][c] - al * g.volume(c) / sys.a_p[d][c] * (dp_face - v.grad_p[d][c]);
        const double u_old_face = f.flux_old[fi] / (rho * f.alpha_old[c] * area);
        u_f += sys.a_t[c] / sys.a_p[d][c] * (u_old_face - f.u_old[d][c]);
        u_f += (1.0 - r_u) * (flux_iter[fi] / (rho * al * area) - u_iter[d][c]);
        fo = sign * rho * al * area * u_f;
        break;
      }
      default: break;
    }
    flux[fi] = sign * fo;
  }
  // With a pressure outlet the level is fixed and the outlet takes up any imbalance.
  if (out_area > 0.0 && t.reference_cell() >= 0) {
    // Mass-flux correction: the outflow carries the inflow minus what the domain stores.
    const TimeCoefficients tc = v.tc;
    const double storage = ordered_sum(n, [&](int c) {
      return t.solid(c) ? 0.0 : rho * g.volume(c) * storage_alpha(f, tc, c) / tc.dt;
    });
    const double target = inflow - storage;
    const bool scale = outflow > 1e-12 * std::abs(target) && outflow > 0.0;
    for (int k = 0; k < nb_faces; ++k) {
      const BoundaryFace& bf = bfs[k];
      if (bf.kind != BoundaryKind::outflow) continue;
      const int c = bf.cell, d = bf.slot / 2;
      const double sign = (bf.slot & 1) ? 1.0 : -1.0;
      const int fi = t.face(c, bf.slot);
      const double fo = scale ? sign * flux[fi] * (target / outflow) : target * g.area(c, d) / out_area;
      flux[fi] = sign * fo;
    }
  }
}

double mass_imbalance(const FlowView& v, const CellArray& flux, CellArray& r) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const FluidFields& f = v.f;
  const int n = g.cells(), ns = t.slots();
  const TimeCoefficients tc = v.tc;
  const double rho = v.p.rho;
  return ordered_sum(n, [&](int c) {
    if (t.solid(c)) {
      r[c] = 0.0;
      return 0.0;
    }
    double acc = rho * g.volume(c) * storage_alpha(f, tc, c) / tc.dt;
    for (int s = 0; s < ns; ++s) acc += ((s & 1) ? 1.0 : -1.0) * flux[t.face(c, s)];
    r[c] = acc;
    return std::abs(acc);
  });
}

void pressure_correction_rhs(const Topology& t, const CellArray& imbalance, PressureCorrectionSystem& pc) {
  const int n = static_cast<int>(imbalance.size());
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) pc.rhs[c] = t.solid(c) ? 0.0 : -imbalance[c];
}

bool assemble_pressure_correction(const FlowView& v, const MomentumSystem& sys, PressureCorrectionSystem& pc,
                                  StencilMatrix& m, double tolerance) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const FluidFields& f = v.f;
  const int n = g.cells(), ns = t.slots(), dim = g.dim();
  const double rho = v.p.rho;

#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    for (int i = 0; i < dim; ++i) {
      // SIMPLEC: the neighbours' corrections are assumed equal to the cell's (a_P - sum a_nb);
      // the floor only guards a degenerate cell (no time term, relaxation or wall).
      const double denom = std::max(sys.a_p[i][c] - sys.sum_nb[c], 1e-3 * sys.a_p[i][c]);
      pc.d_c_now[i][c] = t.solid(c) ? 0.0 : f.alpha[c] * g.volume(c) / denom;
    }
  }
  const bool keep = pc.set && tolerance > 0.0;
  // Whether a coefficient moved by more than the tolerance (NaN counts as moved), or one that was
  // zero changed: an or over cells, the same on any thread count.
  const auto moved = [tolerance](double old, double now) {
    return old != now && !(std::abs(now - old) <= tolerance * std::abs(old));
  };
  bool stale = !keep;
  if (keep) {
    for (int i = 0; i < dim; ++i) {
      const CellArray& a = pc.d_c[i];
      const CellArray& b = pc.d_c_now[i];
#pragma omp parallel for schedule(static) reduction(|| : stale)
      for (int c = 0; c < n; ++c) stale = stale || moved(a[c], b[c]);
    }
    if (!stale && pc.alpha_valid) {
      // k_f = rho alpha_f A dC_f / d with alpha_f and dC_f convex combinations of positive cell
      // values: if every cell's alpha and dC moved by at most ra and rd relative, k_f moved by at
      // most (1 + ra)(1 + rd) - 1. Within the tolerance (less a margin for rounding), no face
      // coefficient can have moved by more, and none need be computed. Maxima: exact on any
      // thread count.
      const auto bounded = [](double r) { return r < 1e300 ? r : 1e300; };   // NaN: too far
      double rd = 0.0, ra = 0.0;
      for (int i = 0; i < dim; ++i) {
        const CellArray& a = pc.d_c[i];
        const CellArray& b = pc.d_c_now[i];
#pragma omp parallel for schedule(static) reduction(max : rd)
        for (int c = 0; c < n; ++c)
          if (a[c] != b[c]) rd = std::max(rd, bounded(a[c] != 0.0 ? std::abs(b[c] - a[c]) / std::abs(a[c]) : 1e300));
      }
#pragma omp parallel for schedule(static) reduction(max : ra)
      for (int c = 0; c < n; ++c)
        if (pc.alpha_set[c] != f.alpha[c])
          ra = std::max(ra, bounded(pc.alpha_set[c] > 0.0 ? std::abs(f.alpha[c] - pc.alpha_set[c]) / pc.alpha_set[c] : 1e300));
      if ((1.0 + ra) * (1.0 + rd) - 1.0 <= tolerance * (1.0 - 1e-9)) return false;
    }
  }
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    for (int s = 0; s < ns; ++s) {
      double k = 0.0;   // solid cells and closed boundary faces
      const int nb = t.neighbour(c, s);
      const int d = s / 2;
      if (t.solid(c)) {
        // identity row
      } else if (nb < 0) {
        const BoundaryFace& bf = t.boundary_faces()[t.boundary_of_face(t.face(c, s))];
        if (bf.kind == BoundaryKind::pressure_outlet)
          k = rho * f.alpha[c] * pc.d_c_now[d][c] * t.area_over_distance(c, s);
      } else {
        const double w = t.weight(g, c, s);
        const double al_f = w * f.alpha[c] + (1.0 - w) * f.alpha[nb];
        const double dcf = w * pc.d_c_now[d][c] + (1.0 - w) * pc.d_c_now[d][nb];
        k = rho * al_f * dcf * t.area_over_distance(c, s);
      }
      pc.coef_now[c * ns + s] = k;
    }
  }

  if (!stale) {
    const int nk = n * ns;
#pragma omp parallel for schedule(static) reduction(|| : stale)
    for (int q = 0; q < nk; ++q) stale = stale || moved(pc.coef[q], pc.coef_now[q]);
    if (!stale) return false;
  }
  pc.alpha_set = f.alpha;
  pc.alpha_valid = true;
  for (int i = 0; i < dim; ++i) pc.d_c[i].swap(pc.d_c_now[i]);
  pc.coef.swap(pc.coef_now);
  pc.set = true;
  fill_pressure_matrix(t, pc, m);
  return true;
}

void fill_pressure_matrix(const Topology& t, const PressureCorrectionSystem& pc, StencilMatrix& m) {
  const int n = static_cast<int>(pc.rhs.size()), ns = t.slots();
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    m.clear_row(c);
    if (t.solid(c)) {
      m.add_diagonal(c, 1.0);
      continue;
    }
    double diag = 0.0;
    for (int s = 0; s < ns; ++s) {
      const double k = pc.coef[c * ns + s];
      diag += k;
      if (t.neighbour(c, s) >= 0) m.add_neighbour(c, s, -k);
    }
    if (c == t.reference_cell()) diag *= 2.0;   // fixes the pressure level, keeps symmetry
    m.add_diagonal(c, diag);
  }
}

void correct(const FlowView& v, PressureCorrectionSystem& pc, FluidFields& f) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const int n = g.cells(), ns = t.slots(), dim = g.dim();
  const double* pp = pc.p_corr.data();

#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    for (int s = 1; s < ns; s += 2) {
      const int nb = t.neighbour(c, s);
      if (nb < 0) continue;
      f.flux[t.face(c, s)] -= pc.coef[c * ns + s] * (pp[nb] - pp[c]);
    }
  }
  for (const BoundaryFace& bf : t.boundary_faces())   // p'_b = 0: outward correction k_b p'_P
    if (bf.kind == BoundaryKind::pressure_outlet)
      f.flux[t.face(bf.cell, bf.slot)] += ((bf.slot & 1) ? 1.0 : -1.0) * pc.coef[bf.cell * ns + bf.slot] * pp[bf.cell];
  green_gauss(g, t, pp,
              [&](int bi, int) { return correction_boundary_value(g, t, pp, t.boundary_faces()[bi]); }, pc.grad_corr);
  const double r_p = v.p.relax_p;
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    if (t.solid(c)) continue;
    f.p[c] += r_p * pp[c];
    for (int i = 0; i < dim; ++i) f.u[i][c] -= pc.d_c[i][c] * pc.grad_corr[i][c];
  }
}

}  // namespace sluice::fluid
