// Standard k-epsilon with wall functions (see k_epsilon.hpp).
#include "solver/fluid/k_epsilon.hpp"


#include <algorithm>
#include <cmath>
#include <stdexcept>


namespace sluice::fluid {

namespace {

std::variant<Upwind, VanLeer> make_convection(TurbulenceConvection s) {
  switch (s) {
    case TurbulenceConvection::upwind: return Upwind{};
    case TurbulenceConvection::van_leer: return VanLeer{};
  }
  throw std::invalid_argument("fluid: unknown turbulence convection scheme");
}

}  // namespace

KEpsilon::KEpsilon(const Grid& g, const Topology& t, const FluidParams& p)
    : convection_(make_convection(p.turbulence_convection)),
      // Where the upwind cell's far side is an inlet, the inlet face is the far-upwind node, as
      // a cell gradient with the boundary value gives it: the shear layer of a step starts at
      // the inlet, and an upwind first face there carries too little of the k and eps made at
      // the lip downstream. Walls, symmetry planes and outflows have zero-gradient k (upwind).
      stencils_(std::visit(
          [&](auto scheme) -> decltype(stencils_) { return FaceStencils<decltype(scheme)>(g, t, true); }, convection_)),
      rho_(p.rho), y_lam_(consts_.y_lam()),
      lp_(p.turbulence_solver) {
  const auto n = static_cast<std::size_t>(g.cells());
  k_.assign(n, std::max(p.initial_k, consts_.k_min));
  eps_.assign(n, std::max(p.initial_epsilon, consts_.eps_min));
  k_old_ = k_;
  eps_old_ = eps_;
  mu_t_.assign(n, 0.0);
  production_.assign(n, 0.0);
  wall_eps_.assign(n, 0.0);
  wall_cell_.assign(n, 0);
  for (const BoundaryFace& bf : t.boundary_faces())
    if (bf.kind == BoundaryKind::wall) wall_cell_[bf.cell] = 1;
  b_.assign(n, 0.0);
  for (auto& m : m_) m = std::make_unique<StencilMatrix>(g, t);
  for (int eq = 0; eq < 2; ++eq) {
    diff_[eq].assign(static_cast<std::size_t>(g.total_faces()), 0.0);
    corr_[eq].assign(static_cast<std::size_t>(g.total_faces()), 0.0);
  }
  solver_ = std::make_unique<LinearSolver>(lp_, g.shape());
  refresh_eddy_viscosity();
}

KEpsilon::KEpsilon(KEpsilon&&) noexcept = default;
KEpsilon& KEpsilon::operator=(KEpsilon&&) noexcept = default;
KEpsilon::~KEpsilon() = default;

void KEpsilon::begin_step() {
  k_old_ = k_;
  eps_old_ = eps_;
}

void KEpsilon::refresh_eddy_viscosity() {
  const int n = static_cast<int>(k_.size());
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) mu_t_[c] = fluid::eddy_viscosity(consts_, rho_, k_[c], eps_[c]);
}

template <class Scheme>
void KEpsilon::face_pass(const FlowView& v, const FaceStencils<Scheme>& fs) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const FluidFields& f = v.f;
  const int n = g.cells(), ns = t.slots();
  const double mu = v.p.mu;
  const std::array<double, 2> inv_sigma{1.0 / consts_.sigma_k, 1.0 / consts_.sigma_eps};
  const std::array<const CellArray*, 2> phi{&k_, &eps_};
  constexpr std::array<double BoundaryFace::*, 2> bvalue{&BoundaryFace::k, &BoundaryFace::eps};
  // Each interior face once, as the high face (odd slot) of its low cell c.
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    if (t.solid(c)) continue;
    for (int s = 1; s < ns; s += 2) {
      const int nb = t.neighbour(c, s);
      if (nb < 0) continue;
      const int fi = t.face(c, s);
      const double fo = f.flux[fi];   // outward from c
      const double w = t.weight(g, c, s), aod = t.area_over_distance(c, s);
      const double al_f = w * f.alpha[c] + (1.0 - w) * f.alpha[nb];
      for (int eq = 0; eq < 2; ++eq) {
        const double gam_f = w * (mu + mu_t_[c] * inv_sigma[eq]) + (1.0 - w) * (mu + mu_t_[nb] * inv_sigma[eq]);
        diff_[eq][fi] = al_f * gam_f * aod;
      }
      if constexpr (Scheme::deferred) {
        const auto& o = fs.at(c, s, fo >= 0.0);
        const int up = fo >= 0.0 ? c : nb, down = fo >= 0.0 ? nb : c;
        for (int eq = 0; eq < 2; ++eq) {
          const CellArray& ph = *phi[eq];
          const double phi_u = ph[up];
          const double phi_uu = o.uu >= 0 ? ph[o.uu] : o.uu == -1 ? phi_u : t.boundary_faces()[-2 - o.uu].*bvalue[eq];
          corr_[eq][fi] = fo * (Scheme::face_value(o.w, phi_uu, phi_u, ph[down]) - phi_u);
        }
      }
    }
  }
}

template <class Scheme>
void KEpsilon::assemble(const FlowView& v, int eq) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const FluidFields& f = v.f;
  const FluidParams& p = v.p;
  const int n = g.cells(), ns = t.slots();
  const double mu = p.mu, inv_relax = 1.0 / p.relax_turb, inv_dt = 1.0 / v.tc.dt;
  const KEpsilonConstants& kc = consts_;
  StencilMatrix& m = *m_[eq];
  const CellArray& phi = eq == 0 ? k_ : eps_;
  const CellArray& phi_old = eq == 0 ? k_old_ : eps_old_;
  const double inv_sigma = 1.0 / (eq == 0 ? kc.sigma_k : kc.sigma_eps);
  const double* diff_f = diff_[eq].data();
  const double* corr_f = corr_[eq].data();
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    m.clear_row(c);
    if (t.solid(c) || (eq == 1 && wall_cell_[c])) {
      m.add_diagonal(c, 1.0);
      b_[c] = t.solid(c) ? phi[c] : wall_eps_[c];
      continue;
    }
    const double vol = g.volume(c), al = f.alpha[c];
    const double gam_p = mu + mu_t_[c] * inv_sigma;
    double ap = 0.0, b = 0.0, correction = 0.0;
    for (int s = 0; s < ns; ++s) {
      const double sign = (s & 1) ? 1.0 : -1.0;
      const int fi = t.face(c, s);
      const double fo = sign * f.flux[fi];
      const int nb = t.neighbour(c, s);
      if (nb >= 0) {
        const double diff = diff_f[fi];
        m.add_neighbour(c, s, -(diff + std::max(-fo, 0.0)));
        ap += diff + std::max(fo, 0.0);
        if constexpr (Scheme::deferred) correction -= sign * corr_f[fi];   // fo (phi_f - phi_u)
        continue;
      }
      const BoundaryFace& bf = t.boundary_faces()[t.boundary_of_face(fi)];
      if (bf.kind == BoundaryKind::inlet) {
        const double diff = al * gam_p * t.area_over_distance(c, s);
        const double value = eq == 0 ? bf.k : bf.eps;
        ap += diff + std::max(fo, 0.0);
        b += (diff + std::max(-fo, 0.0)) * value;
      } else if (bf.kind == BoundaryKind::outflow) {
        ap += std::max(fo, 0.0);
        b += std::max(-fo, 0.0) * phi[c];
      } else if (bf.kind == BoundaryKind::pressure_outlet) {
        ap += std::max(fo, 0.0);
        b += std::max(-fo, 0.0) * (eq == 0 ? bf.k : bf.eps);   // backflow brings the set values in
      }
    }
    const double at = p.rho * al * vol * inv_dt;   // implicit Euler for the turbulence fields
    ap += at;
    b += p.rho * f.alpha_old[c] * vol * phi_old[c] * inv_dt;
    const double kk = std::max(k_[c], kc.k_min), ee = std::max(eps_[c], kc.eps_min);
    const double rate = ee / kk;   // eps / k [1/s]
    if (eq == 0) {
      b += al * vol * production_[c];
      ap += al * vol * p.rho * rate;   // sink rho eps = (rho eps/k) k, implicit
    } else {
      b += al * vol * kc.c1 * production_[c] * rate;
      ap += al * vol * kc.c2 * p.rho * rate;
    }
    const double a_relaxed = ap * inv_relax;
    b += (a_relaxed - ap) * phi[c];
    m.add_diagonal(c, a_relaxed);
    // Every part of b so far is >= 0; the lagged correction must not make the sum negative.
    b_[c] = b + std::max(correction, -b);
  }
}

TurbulenceReport KEpsilon::update(const FlowView& v) {
  const Grid& g = v.g;
  const Topology& t = v.t;
  const FluidFields& f = v.f;
  const int n = g.cells(), ns = t.slots(), dim = g.dim();
  const double mu = v.p.mu;
  const KEpsilonConstants& kc = consts_;

  // Production: mu_t 2 S:S in the interior, the log law in wall cells.
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    if (t.solid(c)) {
      production_[c] = 0.0;
      continue;
    }
    double s2 = 0.0;
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j) {
        const double sij = v.grad_u[3 * i + j][c] + v.grad_u[3 * j + i][c];
        s2 += 0.5 * sij * sij;
      }
    production_[c] = mu_t_[c] * s2;
    if (!wall_cell_[c]) continue;
    double prod = 0.0, weps = 0.0;
    int walls = 0;
    for (int s = 0; s < ns; ++s) {
      if (t.neighbour(c, s) >= 0) continue;
      const BoundaryFace& bf = t.boundary_faces()[t.boundary_of_face(t.face(c, s))];
      if (bf.kind != BoundaryKind::wall) continue;
      const int d = s / 2;
      const double y = t.distance(g, c, s);
      double ut2 = 0.0;
      for (int i = 0; i < dim; ++i)
        if (i != d) ut2 += (f.u[i][c] - bf.u[i]) * (f.u[i][c] - bf.u[i]);
      const double mu_w = fluid::wall_viscosity(kc, rho_, mu, k_[c], y, y_lam_);
      const double tau_w = mu_w * std::sqrt(ut2) / y;
      prod += wall_production(kc, tau_w, k_[c], y);
      weps += wall_epsilon(kc, k_[c], y);
      ++walls;
    }
    production_[c] = prod / walls;
    wall_eps_[c] = weps / walls;
  }

  TurbulenceReport rep;
  // eq = 0: k, eq = 1: eps. eps first uses the current k; k then uses the new eps.
  // The face parts of both equations depend on k and eps of the last step only (mu_t is fixed
  // until the end): one pass over the faces for both.
  std::visit([&](auto scheme) { face_pass<decltype(scheme)>(v, std::get<FaceStencils<decltype(scheme)>>(stencils_)); },
             convection_);
  for (int eq = 1; eq >= 0; --eq) {
    CellArray& phi = eq == 0 ? k_ : eps_;
    std::visit([&](auto scheme) { assemble<decltype(scheme)>(v, eq); }, convection_);
    solver_->compute(*m_[eq]);
    InitialResidual r0;
    const LinearSolveReport lr = solver_->solve(b_.data(), phi.data(), &r0);
    rep.residual = std::max(rep.residual, r0.residual / std::max(r0.norm, 1e-300));
    rep.iterations += lr.iterations;
    rep.converged = rep.converged && lr.converged;
    const double floor = eq == 0 ? kc.k_min : kc.eps_min;
#pragma omp parallel for schedule(static)
    for (int c = 0; c < n; ++c) phi[c] = std::max(phi[c], floor);   // a NaN stays NaN (tests catch it)
  }
  refresh_eddy_viscosity();
  return rep;
}

}  // namespace sluice::fluid
