// Connectivity of the fluid grid (see topology.hpp).
#include "solver/fluid/topology.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kernels/fluid/inlet_profile.hpp"
#include "kernels/fluid/k_epsilon_model.hpp"

namespace sluice::fluid {

double inlet_speed(const InletParams& in, double y) {
  switch (in.profile) {
    case InletProfile::uniform: return uniform_profile(in.u_ref);
    case InletProfile::parabolic: return parabolic_profile(y, in.span_lo, in.span_hi, in.u_ref);
    case InletProfile::power_law: return power_law_profile(y, in.axis_pos, in.radius, in.u_ref, in.exponent);
    case InletProfile::table: return table_profile(y, in.table_pos.data(), in.table_u.data(), in.table_pos.size());
  }
  return 0.0;
}

Topology::Topology(const Grid& g, const FluidParams& p) : slots_(2 * g.dim()) {
  const int nc = g.cells();
  for (int d = 0; d < 3; ++d) {
    const bool lo_p = p.boundary[2 * d].kind == BoundaryKind::periodic;
    const bool hi_p = p.boundary[2 * d + 1].kind == BoundaryKind::periodic;
    if (d < g.dim() && lo_p != hi_p) throw std::invalid_argument("fluid: periodic must be set on both sides of an axis");
    periodic_[d] = d < g.dim() && lo_p;
  }

  solid_.assign(nc, 0);
  for (int c = 0; c < nc; ++c) {
    const Vec3d x = g.centre(c);
    for (const SolidBox& b : p.solids) {
      bool in = true;
      for (int d = 0; d < g.dim(); ++d) in = in && x[d] > b.lo[d] && x[d] < b.hi[d];
      if (in) solid_[c] = 1;
    }
  }

  // 1D geometry per axis: distances and interpolation weights across each face.
  for (int d = 0; d < 3; ++d) {
    const int n = g.n(d);
    dist_lo_[d].assign(n, 0.0);
    dist_hi_[d].assign(n, 0.0);
    w_lo_[d].assign(n, 1.0);
    w_hi_[d].assign(n, 1.0);
    for (int i = 0; i < n; ++i) {
      const bool has_hi = i + 1 < n || periodic_[d];
      const int ih = (i + 1) % n;
      if (has_hi) {
        dist_hi_[d][i] = g.to_hi(d, i) + g.to_lo(d, ih);
        w_hi_[d][i] = g.to_lo(d, ih) / dist_hi_[d][i];
      } else {
        dist_hi_[d][i] = g.to_hi(d, i);
      }
      const bool has_lo = i > 0 || periodic_[d];
      const int il = (i + n - 1) % n;
      if (has_lo) {
        dist_lo_[d][i] = g.to_lo(d, i) + g.to_hi(d, il);
        w_lo_[d][i] = g.to_hi(d, il) / dist_lo_[d][i];
      } else {
        dist_lo_[d][i] = g.to_lo(d, i);
      }
    }
    inv_dist_lo_[d].resize(n);
    inv_dist_hi_[d].resize(n);
    for (int i = 0; i < n; ++i) {
      inv_dist_lo_[d][i] = 1.0 / dist_lo_[d][i];
      inv_dist_hi_[d][i] = 1.0 / dist_hi_[d][i];
    }
  }
  aod_.resize(static_cast<std::size_t>(nc) * slots_);
  for (int c = 0; c < nc; ++c)
    for (int s = 0; s < slots_; ++s) aod_[c * slots_ + s] = g.area(c, s / 2) * inv_distance(g, c, s);

  nb_.assign(static_cast<std::size_t>(nc) * slots_, -1);
  face_.assign(static_cast<std::size_t>(nc) * slots_, -1);
  bface_.assign(g.total_faces(), -1);
  const double c_mu = KEpsilonConstants{}.c_mu;
  bool pressure_fixed = false;
  for (int c = 0; c < nc; ++c) {
    if (!solid_[c]) {
      if (fluid_cells_ == 0) reference_cell_ = c;
      ++fluid_cells_;
    }
    for (int s = 0; s < slots_; ++s) {
      const int d = s / 2, side = s & 1, n = g.n(d), i = g.coord(c, d);
      const int j = side ? i + 1 : i - 1;
      int nb = -1;
      if (j >= 0 && j < n) nb = c + (j - i) * g.stride(d);
      else if (periodic_[d]) nb = c + (((j + n) % n) - i) * g.stride(d);
      const int fi = side ? ((periodic_[d] && i + 1 == n) ? 0 : i + 1) : i;
      const int f = g.face_id(c, d, fi);
      face_[c * slots_ + s] = f;
      if (solid_[c]) continue;
      if (nb >= 0 && !solid_[nb]) {
        nb_[c * slots_ + s] = nb;
        continue;
      }
      BoundaryFace bf{c, s, BoundaryKind::wall};
      if (nb < 0) {   // a side of the box
        const BoundaryParams& bp = p.boundary[s];
        bf.kind = bp.kind;
        if (bp.kind == BoundaryKind::wall) bf.u = bp.wall_velocity;
        if (bp.kind == BoundaryKind::pressure_outlet) {
          Vec3d xf = g.centre(c);
          xf[d] = g.face(d, side ? i + 1 : i);
          bf.p = bp.pressure + p.rho * (p.gravity[0] * xf[0] + p.gravity[1] * xf[1] + p.gravity[2] * xf[2]);
          bf.k = std::max(p.initial_k, KEpsilonConstants{}.k_min);   // what backflow carries in
          bf.eps = std::max(p.initial_epsilon, KEpsilonConstants{}.eps_min);
          pressure_fixed = true;
        }
        if (bp.kind == BoundaryKind::inlet) {
          Vec3d xf = g.centre(c);
          xf[d] = g.face(d, side ? i + 1 : i);
          const double speed = inlet_speed(bp.inlet, xf[bp.inlet.axis]);
          if (speed == 0.0) {
            bf.kind = BoundaryKind::wall;   // outside the profile's span: the inlet pipe's wall
          } else {
            bf.u[d] = side ? -speed : speed;   // normal, into the domain
            bf.k = inlet_k(std::abs(speed), bp.inlet.intensity);
            bf.eps = inlet_epsilon(bf.k, bp.inlet.length_scale, c_mu);
          }
        }
      }
      bface_[f] = static_cast<int>(bfaces_.size());
      bfaces_.push_back(bf);
    }
  }
  if (fluid_cells_ == 0) throw std::invalid_argument("fluid: every cell is solid");
  // Regular runs along x and the cells outside them.
  for (int c = 0; c < nc;) {
    const auto regular = [&](int q) {
      if (solid_[q]) return false;
      for (int s = 0; s < slots_; ++s)
        if (nb_[q * slots_ + s] != q + ((s & 1) ? 1 : -1) * g.stride(s / 2)) return false;
      return true;
    };
    const int row_end = c + g.n(0);
    for (int q = c; q < row_end;) {
      if (!regular(q)) {
        irregular_.push_back(q++);
        continue;
      }
      const int b = q;
      while (q < row_end && regular(q)) ++q;
      runs_.push_back({b, q});
    }
    c = row_end;
  }
  if (pressure_fixed) reference_cell_ = -1;   // the outlet fixes the pressure level
  set_mean_inlet_k(g, p);
}

void Topology::set_mean_inlet_k(const Grid& g, const FluidParams& p) {
  const double c_mu = KEpsilonConstants{}.c_mu;
  for (int s = 0; s < slots_; ++s) {
    const InletParams& in = p.boundary[s].inlet;
    if (p.boundary[s].kind != BoundaryKind::inlet || in.k_from != InletKFrom::mean) continue;
    const int d = s / 2;
    // Inlet faces of a side come only from that side, so kind and slot identify them.
    const auto of_side = [&](const BoundaryFace& bf) { return bf.kind == BoundaryKind::inlet && bf.slot == s; };
    double flux = 0.0, area = 0.0;
    for (const BoundaryFace& bf : bfaces_)
      if (of_side(bf)) {
        flux += g.area(bf.cell, d) * std::abs(bf.u[d]);
        area += g.area(bf.cell, d);
      }
    if (area == 0.0) continue;   // the whole side is wall
    const double k = inlet_k(flux / area, in.intensity), eps = inlet_epsilon(k, in.length_scale, c_mu);
    for (BoundaryFace& bf : bfaces_)
      if (of_side(bf)) {
        bf.k = k;
        bf.eps = eps;
      }
  }
}

}  // namespace sluice::fluid
