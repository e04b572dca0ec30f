// Coupler: see coupler.hpp.
#include "solver/coupling/coupler.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sluice::coupling {

namespace {

/// Default kernel half-width: the largest cell width along the in-plane axes, so that the
/// kernel (support 2h) always spans at least two cells and the weights vary smoothly.
double default_width(const fluid::Grid& g) {
  double h = 0.0;
  for (int d = 0; d < g.dim(); ++d)
    for (int i = 0; i < g.n(d); ++i) h = std::max(h, g.width(d, i));
  return h;
}

double sphere_volume(double d) { return std::numbers::pi / 6.0 * d * d * d; }

}  // namespace

Coupler::Coupler(const fluid::FluidSolver& fs, const CouplingParams& params, double rho_p, bool buoyancy,
                 double rho_added, FieldSet fields)
    : params_(params),
      rho_p_(rho_p),
      buoyancy_(buoyancy),
      pressure_drag_(buoyancy && params.mode != CouplingMode::one_way && params.implicit_pressure_drag),
      rho_added_(rho_added),
      want_accel_(fields.fluid_accel_at_p),
      want_vorticity_(fields.vorticity_at_p),
      extra_split_(pressure_drag_ && (fields.fluid_accel_at_p || fields.vorticity_at_p)),
      dim_(fs.grid().dim()),
      h_(params.kernel_width > 0.0 ? params.kernel_width : default_width(fs.grid())),
      transfer_(fs.grid(), fs.topology(), h_) {
  if (feedback()) {
    const auto nc = static_cast<std::size_t>(fs.grid().cells());
    for (int d = 0; d < dim_; ++d) {
      cell_j_[d].assign(nc, 0.0);
    }
    cell_vol_.assign(nc, 0.0);
    cell_b_.assign(nc, 0.0);   // semi-implicit: the matrix coefficient; explicit: the gain check
    if (!params_.semi_implicit && pressure_drag_) cell_kappa_mass_.assign(nc, 0.0);
  }
}

void Coupler::resize(std::size_t n) {
  if (feedback() && j_step_[0].size() != n) {
    for (int d = 0; d < 3; ++d) j_step_[d].assign(n, 0.0);
    volume_.assign(n, 0.0);
    lambda_step_.assign(n, 0.0);
    kappa_.assign(n, 0.0);
    kappa_m_.assign(n, 0.0);
    if (params_.semi_implicit) {
      for (int d = 0; d < dim_; ++d) {
        u_old_at_p_[d].assign(n, 0.0);
        scratch_p_[d].assign(n, 0.0);
      }
    }
  }
  if (buoyancy_ && accel_[0].size() != n)
    for (int d = 0; d < 3; ++d) accel_[d].assign(n, 0.0);
  if (pressure_drag_ && drag_prev_[0].size() != n) {
    for (int d = 0; d < 3; ++d) drag_prev_[d].assign(n, 0.0);
    share_.assign(n, 1.0);
  }
  if (extra_split_ && x_step_[0].size() != n)
    for (int d = 0; d < 3; ++d) x_step_[d].assign(n, 0.0);
}

void Coupler::ensure_weights(const ParticleStore& s) {
  if (weights_current_ && transfer_.size() == s.size()) return;
  transfer_.update(s);
  weights_current_ = true;
  uf_current_ = unew_current_ = false;
}

ExchangeStats Coupler::initialise(fluid::FluidSolver& fs, ParticleStore& s) {
  resize(s.size());
  grad_p_ = nullptr;
  ExchangeStats st;
  if (feedback()) {
    st = deposit(fs, s);
    fluid::FluidFields& f = fs.fields();
    f.alpha_old = f.alpha;
    f.alpha_old2 = f.alpha;
    f.alpha_raw_old = f.alpha_raw;
    f.alpha_raw_old2 = f.alpha_raw;
    // deposit() also wrote a drag source of zero impulses; clear it (nothing has moved yet).
    for (int d = 0; d < dim_; ++d) std::fill(f.source[d].begin(), f.source[d].end(), 0.0);
    std::fill(f.source_implicit.begin(), f.source_implicit.end(), 0.0);
  }
  gather(fs, s);
  return st;
}

void Coupler::gather(fluid::FluidSolver& fs, ParticleStore& s) {
  resize(s.size());
  ensure_weights(s);
  const fluid::FluidFields& f = fs.fields();
  const std::size_t n = s.size();
  // u_f and alpha_f in one sweep over the weights; after correct() u_f is its interpolation of
  // the same fluid at the same weights (the same numbers), copied.
  const fluid::CellArray* fields[Transfer::kMaxFields];
  double* out[Transfer::kMaxFields];
  int m = 0;
  for (int d = 0; d < dim_; ++d) {
    s.u_f[d].resize(n);
    if (unew_current_) std::copy(scratch_p_[d].begin(), scratch_p_[d].end(), s.u_f[d].begin());
    else {
      fields[m] = &f.u[d];
      out[m++] = s.u_f[d].data();
    }
  }
  s.alpha_f.resize(n);
  fields[m] = &f.alpha;
  out[m++] = s.alpha_f.data();
  transfer_.interpolate_many(fields, out, m);
  for (int d = dim_; d < 3; ++d)   // out of the plane: zero, written once (the store keeps it)
    if (s.u_f[d].size() != s.size()) s.u_f[d].assign(s.size(), 0.0);
  unew_current_ = false;
  uf_current_ = true;
  if (buoyancy_) pressure_accel(fs, s);
  if (want_accel_ || want_vorticity_) {
    fluid_derived(fs);
    const auto spread = [&](std::array<fluid::CellArray, 3>& cell, std::array<DoubleArray, 3>& at_p) {
      for (int d = 0; d < 3; ++d) {
        if (!cell[d].empty()) transfer_.interpolate(cell[d], at_p[d]);
        else if (at_p[d].size() != s.size()) at_p[d].assign(s.size(), 0.0);   // zero by symmetry (2D)
      }
    };
    if (want_accel_) spread(cell_dudt_, s.dufdt);
    if (want_vorticity_) spread(cell_omega_, s.omega_f);
  }
}

void Coupler::fluid_derived(const fluid::FluidSolver& fs) {
  // The fluid changes only in its step (correct() marks these stale): once per fluid step.
  if (derived_current_) return;
  derived_current_ = true;
  const fluid::FluidFields& f = fs.fields();
  const auto nc = static_cast<std::size_t>(fs.grid().cells());
  fs.velocity_gradient(grad_u_);
  const auto g = [&](int i, int d, std::size_t c) { return grad_u_[static_cast<std::size_t>(3 * i + d)][c]; };
  if (want_accel_) {
    // Du/Dt = du/dt + (u . grad) u: the backward difference of the last fluid step (zero at
    // t = 0, where u_old = u) and the convective part of the current field.
    const double dt = fs.params().dt;
    for (int i = 0; i < dim_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      cell_dudt_[ui].resize(nc);
      double* out = cell_dudt_[ui].data();
      for (std::size_t c = 0; c < nc; ++c) {
        double conv = 0.0;
        for (int d = 0; d < dim_; ++d) conv += f.u[static_cast<std::size_t>(d)][c] * g(i, d, c);
        out[c] = fs.topology().solid(static_cast<int>(c)) ? 0.0 : (f.u[ui][c] - f.u_old[ui][c]) / dt + conv;
      }
    }
  }
  if (want_vorticity_) {
    // omega = curl u; in 2D only omega_z = dv/dx - du/dy (the other two stay empty: zero).
    if (dim_ == 3) {
      cell_omega_[0].resize(nc);
      cell_omega_[1].resize(nc);
      for (std::size_t c = 0; c < nc; ++c) {
        cell_omega_[0][c] = g(2, 1, c) - g(1, 2, c);
        cell_omega_[1][c] = g(0, 2, c) - g(2, 0, c);
      }
    }
    cell_omega_[2].resize(nc);
    for (std::size_t c = 0; c < nc; ++c) cell_omega_[2][c] = g(1, 0, c) - g(0, 1, c);
  }
}

void Coupler::pressure_accel(fluid::FluidSolver& fs, const ParticleStore& s) {
  // -grad p of the whole pressure: the solved (periodic part of the) pressure and, along
  // periodic axes, the mean gradient -drive_force that the fluid feels as a body force.
  // The pressure changes only in the fluid step (between deposit and correct): its gradient is
  // computed once per fluid step, not at every gather.
  if (!grad_p_) grad_p_ = &fs.pressure_gradient();
  for (int d = 0; d < dim_; ++d) {
    transfer_.interpolate((*grad_p_)[d], accel_[d]);
    const double drive = fs.drive_force()[d];
    for (double& a : accel_[d]) a = (drive - a) / rho_p_;
  }
  if (pressure_drag_) {
    // Remove the lagged drag-balancing part, with the step's share; the kick adds it implicitly
    // (coupler.hpp).
    const std::size_t n = s.size();
    for (int d = 0; d < dim_; ++d)
      for (std::size_t i = 0; i < n; ++i)
        accel_[d][i] -= (1.0 / share_[i] - 1.0) * drag_prev_[d][i] / (rho_p_ * sphere_volume(s.d[i]));
  }
}

void Coupler::begin_step(fluid::FluidSolver& fs, const ParticleStore& s) {
  if (pressure_drag_) {
    // The share alpha_i is frozen over the step (alpha_f at the step's start), so that the kicks,
    // the deposit's B_c and the periodic-axis balance in correct() all use one value.
    share_ = s.alpha_f;
    pressure_accel(fs, s);
  }
  if (!feedback()) return;
  for (int d = 0; d < 3; ++d) std::fill(j_step_[d].begin(), j_step_[d].end(), 0.0);
  if (extra_split_)
    for (int d = 0; d < 3; ++d) std::fill(x_step_[d].begin(), x_step_[d].end(), 0.0);
  std::fill(lambda_step_.begin(), lambda_step_.end(), 0.0);
}

DragImpulseOut Coupler::kick_out() noexcept {
  DragImpulseOut o;
  if (!feedback()) return o;
  for (int d = 0; d < 3; ++d) o.j[d] = j_step_[d].data();
  o.lambda = lambda_step_.data();
  if (extra_split_)
    for (int d = 0; d < 3; ++d) o.x[d] = x_step_[d].data();
  return o;
}

LocalAccel Coupler::local_accel() const noexcept {
  LocalAccel a;
  if (buoyancy_)
    for (int d = 0; d < 3; ++d) a.a[d] = accel_[d].data();
  if (pressure_drag_) a.drag_share = share_.data();
  return a;
}

ExchangeStats Coupler::deposit(fluid::FluidSolver& fs, const ParticleStore& s) {
  ExchangeStats st;
  if (!feedback()) return st;
  resize(s.size());
  ensure_weights(s);
  const fluid::Grid& g = fs.grid();
  const fluid::Topology& topo = fs.topology();
  fluid::FluidFields& f = fs.fields();
  const std::size_t n = s.size();
  const int nc = g.cells();
  const double dt = fs.params().dt;
  dt_ = dt;

  // Volume (alpha_f^{n+1}), the drag reaction's explicit part and the implicit coefficient in
  // one sweep over the weights. kappa_i = 1 - exp(-lambda), the particle's sensitivity to the
  // fluid velocity over the step; kappa_m_i that of its drag impulse (times alpha_i with
  // pressure_drag: the drag's own share).
  for (std::size_t i = 0; i < n; ++i) volume_[i] = sphere_volume(s.d[i]);
  for (std::size_t i = 0; i < n; ++i) {
    kappa_[i] = -std::expm1(-lambda_step_[i]);
    kappa_m_[i] = kappa_[i] * rho_p_ * volume_[i] * (pressure_drag_ ? share_[i] : 1.0);
  }
  if (pressure_drag_ && rho_added_ > 0.0)   // the added mass's share of the sensitivity (coupler.hpp)
    for (std::size_t i = 0; i < n; ++i)
      kappa_m_[i] = kappa_[i] * volume_[i] * (share_[i] * rho_p_ - (1.0 - share_[i]) * rho_added_);
  {
    const double* values[5] = {volume_.data(), kappa_m_.data()};   // 2 + up to 3 impulses
    fluid::CellArray* cells[5] = {&cell_vol_, &cell_b_};
    int m = 2;
    for (int d = 0; d < dim_; ++d) {
      values[m] = j_step_[d].data();
      cells[m++] = &cell_j_[d];
    }
    if (m <= Transfer::kMaxFields) transfer_.deposit_many(values, cells, m);
    else {   // 3D: five sums
      transfer_.deposit_many(values, cells, 2);
      transfer_.deposit_many(values + 2, cells + 2, m - 2);
    }
  }
  if (f.alpha_raw.size() != static_cast<std::size_t>(nc)) f.alpha_raw.assign(static_cast<std::size_t>(nc), 1.0);
  std::size_t floored = 0;
  double min_alpha = 1.0;
#pragma omp parallel for schedule(static) reduction(+ : floored) reduction(min : min_alpha) if (n >= kParallelParticles)
  for (int c = 0; c < nc; ++c) {
    if (topo.solid(c)) continue;
    const double a = 1.0 - cell_vol_[static_cast<std::size_t>(c)] / g.volume(c);
    min_alpha = std::min(min_alpha, a);
    if (a < params_.alpha_floor) ++floored;
    f.alpha[static_cast<std::size_t>(c)] = std::max(a, params_.alpha_floor);
    f.alpha_raw[static_cast<std::size_t>(c)] = a;
  }
  st.floored_cells = floored;
  st.min_alpha = min_alpha;

  if (!params_.semi_implicit) {
    // The explicit reaction's amplification factor per cell (coupler.hpp): G_c + kappa_c, with
    // G_c = sum w kappa_m / m_f,c and kappa_c = sum w m kappa / sum w m (sum w m = rho_p times the
    // deposited volume). Without pressure_drag sum w m kappa is cell_b_ itself; with it kappa_m
    // carries the drag share, so m kappa is deposited on its own (kappa_ is not needed after this
    // step in the explicit mode: it is turned into m kappa in place).
    const fluid::CellArray* km = &cell_b_;
    if (pressure_drag_) {
      for (std::size_t i = 0; i < n; ++i) kappa_[i] *= rho_p_ * volume_[i];
      std::fill(cell_kappa_mass_.begin(), cell_kappa_mass_.end(), 0.0);
      transfer_.deposit(kappa_.data(), cell_kappa_mass_);
      km = &cell_kappa_mass_;
    }
    const double rho_f = fs.params().rho;
    for (int c = 0; c < nc; ++c) {
      const auto k = static_cast<std::size_t>(c);
      if (topo.solid(c) || cell_vol_[k] <= 0.0) continue;
      const double gain = cell_b_[k] / (f.alpha[k] * rho_f * g.volume(c)) + (*km)[k] / (rho_p_ * cell_vol_[k]);
      if (gain > st.explicit_gain) {
        st.explicit_gain = gain;
        st.explicit_gain_cell = c;
      }
    }
  }
  if (params_.semi_implicit) {
    // The fluid of t^n at the particles: what the last gather put into u_f, if nothing has moved
    // since (the same weights and fluid), else interpolated.
    for (int d = 0; d < dim_; ++d) u_old_at_p_[d].resize(n);
    if (uf_current_) {
      for (int d = 0; d < dim_; ++d) std::copy(s.u_f[d].begin(), s.u_f[d].end(), u_old_at_p_[d].begin());
    } else {
      const fluid::CellArray* fields[3];
      double* out[3];
      for (int d = 0; d < dim_; ++d) {
        fields[d] = &f.u[d];
        out[d] = u_old_at_p_[d].data();
      }
      transfer_.interpolate_many(fields, out, dim_);
    }
  }
#pragma omp parallel for schedule(static) if (n >= kParallelParticles)
  for (int c = 0; c < nc; ++c) {
    const auto k = static_cast<std::size_t>(c);
    const double vdt = g.volume(c) * dt;
    const double b = params_.semi_implicit ? cell_b_[k] / vdt : 0.0;
    for (int d = 0; d < dim_; ++d) f.source[d][k] = -cell_j_[d][k] / vdt + (b != 0.0 ? b * f.u[d][k] : 0.0);
    f.source_implicit[k] = b;
  }
  return st;
}

void Coupler::correct(const fluid::FluidSolver& fs, ParticleStore& s, ExchangeStats& st) {
  grad_p_ = nullptr;   // the fluid step has changed the pressure
  derived_current_ = false;   // and the velocity
  uf_current_ = unew_current_ = false;
  if (!feedback()) return;
  const fluid::Grid& g = fs.grid();
  const fluid::FluidFields& f = fs.fields();
  const std::size_t n = s.size();
  const int nc = g.cells();
  const double dt = dt_;
  // What the fluid received: sum_c V_c dt (source - source_implicit u^{n+1}).
  for (int d = 0; d < dim_; ++d) {
    double sum = 0.0;
    for (int c = 0; c < nc; ++c) {
      const auto k = static_cast<std::size_t>(c);
      sum += g.volume(c) * dt * (f.source[d][k] - f.source_implicit[k] * f.u[d][k]);
    }
    st.to_fluid[d] = sum;
  }
  if (params_.semi_implicit) {
    {
      const fluid::CellArray* fields[3];
      double* out[3];
      for (int d = 0; d < dim_; ++d) {
        scratch_p_[d].resize(transfer_.size());
        fields[d] = &f.u[d];
        out[d] = scratch_p_[d].data();
      }
      transfer_.interpolate_many(fields, out, dim_);
      unew_current_ = scratch_p_[0].size() == transfer_.size();
    }
    for (int d = 0; d < dim_; ++d) {
      double* u = s.u[d].data();
      const double* un = scratch_p_[d].data();
      const double* uo = u_old_at_p_[d].data();
      double* j = j_step_[d].data();
      const double* km = kappa_m_.data();
      const double* ka = kappa_.data();
#pragma omp parallel for schedule(static) if (n >= kParallelParticles)
      for (std::size_t i = 0; i < n; ++i) {
        u[i] += ka[i] * (un[i] - uo[i]);
        j[i] += km[i] * (un[i] - uo[i]);   // the drag's share, the same coefficient as B_c's
      }
      if (extra_split_ && rho_added_ > 0.0) {
        // The added-mass impulse -m_A du follows the correction too.
        double* x = x_step_[d].data();
        for (std::size_t i = 0; i < n; ++i) x[i] -= rho_added_ * volume_[i] * ka[i] * (un[i] - uo[i]);
      }
    }
  }
  if (pressure_drag_) {
    // Along a periodic axis the mean pressure gradient is the drive (fixed, or set by the flow
    // rate), not the solved pressure, so the solved grad p holds only the non-uniform part of the
    // drag's reaction there, and the lagged part removed at the gather misses the mean: the
    // stabilisation's net impulse along the axis, sum_i k_i (F_i^{n+1} - F_i^n) dt with
    // k_i = 1/alpha_i - 1, would be a momentum source of its own (one step's k F dt, measured in
    // a fluidised suspension). It is removed from every particle in proportion to its mass, which
    // keeps the local (non-uniform) stabilisation and the exact mean pressure force.
    const fluid::Topology& topo = fs.topology();
    for (int d = 0; d < dim_; ++d) {
      if (!topo.periodic(d)) continue;
      double impulse = 0.0, mass = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double drag = extra_split_ ? j_step_[d][i] - x_step_[d][i] : j_step_[d][i];
        impulse += (1.0 / share_[i] - 1.0) * (drag - drag_prev_[d][i] * dt);
        mass += rho_p_ * volume_[i];
      }
      if (mass <= 0.0) continue;
      const double du = impulse / mass;
      for (std::size_t i = 0; i < n; ++i) s.u[d][i] -= du;
    }
    for (int d = 0; d < dim_; ++d)
      for (std::size_t i = 0; i < n; ++i)
        drag_prev_[d][i] = (extra_split_ ? j_step_[d][i] - x_step_[d][i] : j_step_[d][i]) / dt;
  }
  for (int d = 0; d < dim_; ++d) {
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) sum += j_step_[d][i];
    st.to_particles[d] = sum;
  }
}

std::size_t Coupler::bytes() const noexcept {
  std::size_t b = transfer_.bytes();
  const auto add = [&](const auto& v) { b += v.capacity() * sizeof(double); };
  for (int d = 0; d < 3; ++d) {
    add(j_step_[d]); add(u_old_at_p_[d]); add(scratch_p_[d]); add(accel_[d]);
    add(cell_j_[d]); add(drag_prev_[d]); add(x_step_[d]); add(cell_dudt_[d]); add(cell_omega_[d]);
  }
  for (const auto& v : grad_u_) add(v);
  add(volume_); add(lambda_step_); add(kappa_m_); add(kappa_); add(cell_b_); add(cell_vol_); add(cell_kappa_mass_); add(share_);
  return b;
}

std::vector<std::string> Coupler::array_names() const {
  std::vector<std::string> v{"weights"};
  if (feedback()) {
    v.insert(v.end(), {"drag_impulse", "cell_drag_impulse", "cell_solid_volume", "drag_lambda", "kappa",
                       "cell_implicit_coefficient"});
    if (params_.semi_implicit) v.push_back("fluid_u_old");
    else if (pressure_drag_) v.push_back("cell_kappa_mass");
  }
  if (buoyancy_) v.push_back("pressure_gradient_accel");
  if (pressure_drag_) v.insert(v.end(), {"previous_drag", "drag_share"});
  if (want_accel_ || want_vorticity_) v.push_back("velocity_gradient");
  if (want_accel_) v.push_back("cell_fluid_acceleration");
  if (want_vorticity_) v.push_back("cell_vorticity");
  if (extra_split_) v.push_back("added_mass_lift_impulse");
  return v;
}

}  // namespace sluice::coupling
