// The fluid phase time step (see fluid_solver.hpp).
#include "solver/fluid/fluid_solver.hpp"
#include <Eigen/Core>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <cmath>
#include <stdexcept>

#include "solver/fluid/gradient.hpp"
#include "solver/fluid/ordered_sum.hpp"

namespace sluice::fluid {

namespace {

/// Grids from which the linear solvers' matrix-vector products run on the OpenMP threads (not
/// measured above 54 000 cells, where they did not pay yet).
constexpr int kThreadedProductCells = 100'000;

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::variant<Upwind, Central, Quick> make_scheme(ConvectionScheme s) {
  switch (s) {
    case ConvectionScheme::upwind: return Upwind{};
    case ConvectionScheme::central: return Central{};
    case ConvectionScheme::quick: return Quick{};
  }
  throw std::invalid_argument("fluid: unknown convection scheme");
}

std::variant<NoTurbulence, KEpsilon> make_turbulence(const Grid& g, const Topology& t, const FluidParams& p) {
  if (p.turbulence == TurbulenceModel::k_epsilon) return KEpsilon(g, t, p);
  return NoTurbulence{};
}

/// PISO does not under-relax: its relaxation factors are 1 whatever the parameters say.
FluidParams normalised(FluidParams p) {
  if (p.algorithm == Algorithm::piso) p.relax_u = p.relax_p = p.relax_turb = 1.0;
  if (p.max_outer < 1 || p.correctors < 1) throw std::invalid_argument("fluid: max_outer and correctors must be >= 1");
  return p;
}

}  // namespace

FluidSolver::FluidSolver(FluidParams params)
    : params_(normalised(std::move(params))),
      grid_(Grid::from_params(params_)),
      topo_(grid_, params_),
      fields_(grid_),
      msys_(grid_, topo_),
      pc_(grid_, topo_),
      lanes_{MomentumLane{StencilMatrix(grid_, topo_), LinearSolver(params_.momentum_solver, grid_.shape())},
             MomentumLane{StencilMatrix(grid_, topo_), LinearSolver(params_.momentum_solver, grid_.shape())}},
      p_matrix_(grid_, topo_),
      // A kept operator serves the solves of several outer iterations: `auto` then takes the
      // crossover of two or more solves per factorisation.
      p_solver_(params_.pressure_solver, grid_.shape(),
                params_.pressure_matrix_tolerance > 0.0 ? std::max(params_.correctors, 2) : params_.correctors),
      scheme_(make_scheme(params_.convection)),
      stencils_(std::visit(
          [&](auto scheme) -> decltype(stencils_) { return FaceStencils<decltype(scheme)>(grid_, topo_, false); },
          scheme_)),
      turb_(make_turbulence(grid_, topo_, params_)),
      drive_(params_.drive_force) {
  const auto n = static_cast<std::size_t>(grid_.cells());
  for (int d = 0; d < grid_.dim(); ++d) {
    grad_p_[d].assign(n, 0.0);
    u_iter_[d].assign(n, 0.0);
    grad_p_asm_[d].assign(n, 0.0);
    u_jacobi_[d].assign(n, 0.0);
    for (int i = 0; i < grid_.dim(); ++i) grad_u_[3 * i + d].assign(n, 0.0);
    for (int c = 0; c < grid_.cells(); ++c)
      fields_.u[d][c] = topo_.solid(c) ? 0.0 : params_.initial_velocity[d];
  }
  flux_iter_.assign(static_cast<std::size_t>(grid_.total_faces()), 0.0);
  imbalance_.assign(n, 0.0);
  initialise_fluxes();
}

void FluidSolver::initialise_fluxes() {
  const Grid& g = grid_;
  const Topology& t = topo_;
  FluidFields& f = fields_;
  const int n = g.cells(), ns = t.slots();
  for (int c = 0; c < n; ++c)
    for (int s = 1; s < ns; s += 2)
      if (const int nb = t.neighbour(c, s); nb >= 0) {
        const int d = s / 2;
        const double w = t.weight(g, c, s);
        const double al = w * f.alpha[c] + (1.0 - w) * f.alpha[nb];
        f.flux[t.face(c, s)] = params_.rho * al * g.area(c, d) * (w * f.u[d][c] + (1.0 - w) * f.u[d][nb]);
      }
  for (const BoundaryFace& bf : t.boundary_faces()) {
    const int d = bf.slot / 2;
    const double a = params_.rho * f.alpha[bf.cell] * g.area(bf.cell, d);
    if (bf.kind == BoundaryKind::wall || bf.kind == BoundaryKind::inlet)
      f.flux[t.face(bf.cell, bf.slot)] = a * bf.u[d];
    else if (bf.kind == BoundaryKind::outflow || bf.kind == BoundaryKind::pressure_outlet)
      f.flux[t.face(bf.cell, bf.slot)] = a * f.u[d][bf.cell];   // zero gradient
  }
  f.flux_old = f.flux;
  for (int d = 0; d < g.dim(); ++d) f.u_old[d] = f.u_old2[d] = f.u[d];
}

double FluidSolver::solve_component(MomentumLane& lane, int i, double& norm_out) {
  const bool shared = lane.assembly == assemblies_ && !lane.matrix.has_self_neighbours();
  fill_momentum_matrix(grid_, topo_, msys_, i, lane.matrix, shared);
  lane.assembly = assemblies_;
  lane.solver.compute(lane.matrix);
  InitialResidual r0;
  const LinearSolveReport r = lane.solver.solve(msys_.b[i].data(), fields_.u[i].data(), &r0);
  norm_out = r0.norm;
  lane.iterations += r.iterations;
  lane.converged = lane.converged && r.converged;
  return r0.residual;
}

void FluidSolver::velocity_gradients() {
  const Grid& g = grid_;
  const Topology& t = topo_;
  const FluidFields& f = fields_;
  for (int i = 0; i < g.dim(); ++i) {
    std::array<CellArray, 3> gi;
    for (int d = 0; d < g.dim(); ++d) gi[d].swap(grad_u_[3 * i + d]);
    green_gauss(g, t, f.u[i].data(),
                [&](int bi, int c) { return velocity_boundary_value(f, t.boundary_faces()[bi], i, c); }, gi);
    for (int d = 0; d < g.dim(); ++d) gi[d].swap(grad_u_[3 * i + d]);
  }
}

void FluidSolver::velocity_gradient(std::array<CellArray, 9>& out) const {
  const Grid& g = grid_;
  const Topology& t = topo_;
  const FluidFields& f = fields_;
  const auto n = static_cast<std::size_t>(g.cells());
  for (int i = 0; i < g.dim(); ++i) {
    std::array<CellArray, 3> gi;
    for (int d = 0; d < g.dim(); ++d) {
      gi[d].swap(out[static_cast<std::size_t>(3 * i + d)]);
      gi[d].resize(n);
    }
    green_gauss(g, t, f.u[i].data(),
                [&](int bi, int c) { return velocity_boundary_value(f, t.boundary_faces()[bi], i, c); }, gi);
    for (int d = 0; d < g.dim(); ++d) gi[d].swap(out[static_cast<std::size_t>(3 * i + d)]);
  }
}

void FluidSolver::pressure_gradient_now() {
  const FluidFields& f = fields_;
  green_gauss(grid_, topo_, f.p.data(),
              [&](int bi, int) { return pressure_boundary_value(grid_, topo_, f.p.data(), topo_.boundary_faces()[bi]); },
              grad_p_);
}

void FluidSolver::jacobi_velocity() {
  // u = (b + alpha V (grad p at assembly - grad p now) + sum a_nb u_nb) / a_P with the momentum
  // matrix of this outer iteration: PISO's H(u)/a_P - (alpha V / a_P) grad p.
  const Grid& g = grid_;
  const Topology& t = topo_;
  FluidFields& f = fields_;
  const int n = g.cells(), ns = t.slots(), dim = g.dim();
  for (int i = 0; i < dim; ++i) {
    const CellArray& u = f.u[i];
    CellArray& out = u_jacobi_[i];
#pragma omp parallel for schedule(static)
    for (int c = 0; c < n; ++c) {
      double h = msys_.b[i][c];
      if (!t.solid(c)) h += f.alpha[c] * g.volume(c) * (grad_p_asm_[i][c] - grad_p_[i][c]);
      for (int s = 0; s < ns; ++s)
        if (const int nb = t.neighbour(c, s); nb >= 0) h += msys_.a_nb[c * ns + s] * u[nb];
      out[c] = h * msys_.inv_a_p[i][c];
    }
    f.u[i].swap(out);
  }
}

template <class Turb>
void FluidSolver::update_turbulence(Turb& turb, const FlowView& view, StepReport& rep) {
  const auto t0 = Clock::now();
  velocity_gradients();   // production uses the corrected velocity
  const TurbulenceReport tr = turb.update(view);
  rep.turbulence_residual = tr.residual;
  rep.turbulence_iterations += tr.iterations;
  rep.linear_solves_converged = rep.linear_solves_converged && tr.converged;
  times_.turbulence += seconds_since(t0);
}

template <class Scheme, class Turb>
void FluidSolver::outer_iteration(Turb& turb, const TimeCoefficients& tc, bool with_turbulence, StepReport& rep) {
  const Grid& g = grid_;
  const Topology& t = topo_;
  FluidFields& f = fields_;
  const int dim = g.dim();
  const FlowView view{g, t, params_, f, grad_p_, grad_u_, tc, drive_};

  auto t0 = Clock::now();
  for (int d = 0; d < dim; ++d) u_iter_[d] = f.u[d];
  flux_iter_ = f.flux;
  pressure_gradient_now();
  velocity_gradients();
  assemble_momentum<Scheme>(view, std::get<FaceStencils<Scheme>>(stencils_), turb, msys_);
  ++assemblies_;
  times_.assembly += seconds_since(t0);

  // The pressure-correction matrix depends on the momentum coefficients only: it is assembled
  // now and factorised (once for every corrector of this iteration) beside the momentum solves
  // when there are two threads. Both are thread-count independent, so the order does not matter.
  t0 = Clock::now();
  const bool refactor = assemble_pressure_correction(view, msys_, pc_, p_matrix_, params_.pressure_matrix_tolerance);
  times_.assembly += seconds_since(t0);
  if (refactor) ++operator_setups_;
  std::array<double, 3> norm{0, 0, 0};
  std::exception_ptr failed;
  const auto factorise = [&] {
    const auto t1 = Clock::now();
    try {
      p_solver_.compute(p_matrix_.matrix());
    } catch (...) {
      failed = std::current_exception();
    }
    times_.pressure_factor += seconds_since(t1);
  };
  // Momentum components c in [from, to) on one lane (each component's solve is independent of
  // the others and of the lane: the same bits however they are shared out).
  std::exception_ptr failed_lane[2];
  const auto momentum = [&](int l, int from, int to) {
    const auto t1 = Clock::now();
    try {
      for (int i = from; i < to; ++i) rep.momentum_residual[i] = solve_component(lanes_[l], i, norm[i]);
    } catch (...) {
      failed_lane[l] = std::current_exception();
    }
    return seconds_since(t1);
  };
  for (MomentumLane& l : lanes_) {
    l.iterations = 0;
    l.converged = true;
  }
  const bool two = omp_get_max_threads() > 1;
  if (two && refactor) {
    // The factorisation beside the momentum solves.
#pragma omp parallel sections num_threads(2)
    {
#pragma omp section
      factorise();
#pragma omp section
      times_.momentum_solve += momentum(0, 0, dim);
    }
  } else if (two && dim > 1) {
    // Component 0 beside the others; the phase time is the longer lane's.
    double lane_time[2] = {0.0, 0.0};
#pragma omp parallel sections num_threads(2)
    {
#pragma omp section
      lane_time[0] = momentum(0, 0, 1);
#pragma omp section
      lane_time[1] = momentum(1, 1, dim);
    }
    times_.momentum_solve += std::max(lane_time[0], lane_time[1]);
  } else {
    // Outside a parallel region: a region here, even of one thread, would make the solvers'
    // own parallel loops nested teams, which are not pooled.
    if (refactor) factorise();
    times_.momentum_solve += momentum(0, 0, dim);
  }
  for (const MomentumLane& l : lanes_) {
    rep.momentum_iterations += l.iterations;
    rep.linear_solves_converged = rep.linear_solves_converged && l.converged;
  }
  // Exceptions cannot leave an OpenMP region: each section keeps its own, rethrown here.
  if (failed) std::rethrow_exception(failed);
  for (const std::exception_ptr& e : failed_lane)
    if (e) std::rethrow_exception(e);
  const double norm_max = std::max({norm[0], norm[1], norm[2]});
  for (int i = 0; i < dim; ++i) rep.momentum_residual[i] = norm_max > 0.0 ? rep.momentum_residual[i] / norm_max : 0.0;

  const int nf = static_cast<int>(f.flux.size());
  for (int k = 0; k < params_.correctors; ++k) {
    t0 = Clock::now();
    if (k > 0) {   // PISO: the velocity of the corrected neighbours and pressure, then fluxes anew
      if (k == 1)
        for (int d = 0; d < dim; ++d) grad_p_asm_[d] = grad_p_[d];
      pressure_gradient_now();
      jacobi_velocity();
    }
    const bool last = k + 1 == params_.correctors;   // what is reported comes from the last one
    predict_fluxes(view, msys_, u_iter_, flux_iter_, f.flux);
    const double imb = mass_imbalance(view, f.flux, imbalance_);
    const double flux_scale =
        last ? std::max(ordered_sum(nf, [&](int q) { return std::abs(f.flux[q]); }), 1e-300) : 1.0;
    rep.continuity_residual = imb / flux_scale;
    pressure_correction_rhs(t, imbalance_, pc_);
    times_.correction += seconds_since(t0);

    t0 = Clock::now();
    pc_.p_corr.setZero();
    const LinearSolveReport pr = p_solver_.solve(pc_.rhs, pc_.p_corr);
    rep.pressure_iterations += pr.iterations;
    rep.pressure_solver_residual = pr.residual;
    rep.linear_solves_converged = rep.linear_solves_converged && pr.converged;
    times_.pressure_solve += seconds_since(t0);

    t0 = Clock::now();
    correct(view, pc_, f);
    if (last) {
      const double imb_after = mass_imbalance(view, f.flux, imbalance_);
      rep.mass_imbalance = imb_after / flux_scale;
      double mx = 0.0;
      for (double r : imbalance_) mx = std::max(mx, std::abs(r));
      rep.max_cell_imbalance = mx;
    }
    times_.correction += seconds_since(t0);
  }

  if constexpr (Turb::active)
    if (with_turbulence) update_turbulence(turb, view, rep);
}

StepReport FluidSolver::step() {
  // Eigen's threaded sparse products (its only threading) cost more than they save on these
  // grids: 10 % slower at 6000 cells on two threads, no faster at 54 000 (perf/README.md).
  // A process-wide setting, set here because no two fluid steps run at once.
  Eigen::setNbThreads(grid_.cells() >= kThreadedProductCells ? 0 : 1);
  FluidFields& f = fields_;
  const int dim = grid_.dim();
  for (int d = 0; d < dim; ++d) {
    f.u_old2[d].swap(f.u_old[d]);
    f.u_old[d] = f.u[d];
  }
  f.flux_old = f.flux;
  if (auto* ke = std::get_if<KEpsilon>(&turb_)) ke->begin_step();
  const double dt = params_.dt;
  const TimeCoefficients tc = (params_.time_scheme == TimeScheme::bdf2 && steps_ > 0 && !params_.steady)
                                  ? TimeCoefficients::bdf2(dt)
                                  : TimeCoefficients::euler(dt);
  const bool piso = params_.algorithm == Algorithm::piso;
  StepReport rep;
  std::visit(
      [&](auto scheme, auto& turb) {
        using Scheme = decltype(scheme);
        using Turb = std::decay_t<decltype(turb)>;
        for (int it = 0; it < params_.max_outer; ++it) {
          StepReport r;
          outer_iteration<Scheme>(turb, tc, !piso, r);
          rep.outer_iterations = it + 1;
          rep.momentum_iterations += r.momentum_iterations;
          rep.pressure_iterations += r.pressure_iterations;
          rep.turbulence_iterations += r.turbulence_iterations;
          rep.linear_solves_converged = rep.linear_solves_converged && r.linear_solves_converged;
          rep.momentum_residual = r.momentum_residual;
          rep.continuity_residual = r.continuity_residual;
          rep.mass_imbalance = r.mass_imbalance;
          rep.max_cell_imbalance = r.max_cell_imbalance;
          rep.turbulence_residual = r.turbulence_residual;
          rep.pressure_solver_residual = r.pressure_solver_residual;
          double worst = std::max(r.continuity_residual, r.turbulence_residual);
          for (int i = 0; i < dim; ++i) worst = std::max(worst, r.momentum_residual[i]);
          if (worst < params_.outer_tol) {
            rep.converged = true;
            break;
          }
        }
        // Plain PISO iterates nothing: its one pass is the whole step.
        if (piso && params_.max_outer == 1) rep.converged = true;
        if constexpr (Turb::active)
          if (piso) {
            const FlowView view{grid_, topo_, params_, f, grad_p_, grad_u_, tc, drive_};
            update_turbulence(turb, view, rep);
          }
      },
      scheme_, turb_);

  // Flow-rate control on periodic axes: the force that restores the bulk velocity in one step.
  for (int d = 0; d < dim; ++d) {
    if (!std::isfinite(params_.bulk_velocity[d]) || !topo_.periodic(d)) continue;
    double q = 0.0, vol = 0.0;
    for (int c = 0; c < grid_.cells(); ++c)
      if (!topo_.solid(c)) {
        q += f.alpha[c] * f.u[d][c] * grid_.volume(c);
        vol += f.alpha[c] * grid_.volume(c);
      }
    drive_[d] += params_.rho * (params_.bulk_velocity[d] - q / vol) / dt;
  }
  f.alpha_old2 = f.alpha_old;
  f.alpha_old = f.alpha;
  if (!f.alpha_raw.empty()) {
    f.alpha_raw_old2 = f.alpha_raw_old;
    f.alpha_raw_old = f.alpha_raw;
  }
  time_ += dt;
  ++steps_;
  return rep;
}

int FluidSolver::solve_steady(int max_steps, double tol, StepReport* last) {
  for (int s = 0; s < max_steps; ++s) {
    const StepReport r = step();
    if (last) *last = r;
    double worst = r.continuity_residual;
    for (int i = 0; i < grid_.dim(); ++i) worst = std::max(worst, r.momentum_residual[i]);
    if (worst < tol && r.turbulence_residual < tol) return s + 1;
  }
  return -1;
}

const std::array<CellArray, 3>& FluidSolver::pressure_gradient() {
  pressure_gradient_now();
  return grad_p_;
}

double FluidSolver::net_mass_imbalance() const {
  double sum = 0.0;
  for (double r : imbalance_) sum += r;
  return sum;
}

}  // namespace sluice::fluid
