// Connectivity of the fluid grid: for every cell and each of its 2*dim faces ("slots",
// s = 2 d + side, side 0 low / 1 high) the neighbour cell or a boundary-face record, with the
// cell mask and the boundary conditions of FluidParams folded in. Steps and obstacles are only
// solid cells: a face between a fluid and a solid cell is a no-slip wall like any other, so no
// physics code knows about geometry. Periodic axes wrap the neighbour. Units: m, m/s.
#pragma once

#include <cstdint>
#include <vector>

#include "solver/fluid/grid.hpp"

namespace sluice::fluid {

/// Speed of an inlet's profile (into the domain, normal to the side) at coordinate y along the
/// profile's axis (kernels/fluid/inlet_profile.hpp) [m/s].
[[nodiscard]] double inlet_speed(const InletParams& in, double y);

/// A face on the boundary of the fluid region, seen from its one fluid cell.
struct BoundaryFace {
  int cell;              ///< fluid cell owning the face
  int slot;              ///< slot of the face in that cell (2 d + side)
  BoundaryKind kind;     ///< wall, inlet, outflow, pressure outlet or symmetry (never periodic)
  Vec3d u{0, 0, 0};      ///< prescribed velocity (wall, inlet) [m/s]
  double k = 0.0;        ///< inlet (pressure outlet: backflow) turbulent kinetic energy [m^2/s^2]
  double eps = 0.0;      ///< inlet (pressure outlet: backflow) dissipation [m^2/s^3]
  double p = 0.0;        ///< pressure outlet: static pressure on the face [Pa]
};

class Topology {
 public:
  Topology(const Grid& grid, const FluidParams& params);

  [[nodiscard]] int slots() const noexcept { return slots_; }
  [[nodiscard]] bool solid(int c) const noexcept { return solid_[c] != 0; }
  /// Neighbour across slot s, or -1 for a boundary (domain side or solid cell).
  [[nodiscard]] int neighbour(int c, int s) const noexcept { return nb_[c * slots_ + s]; }
  [[nodiscard]] int face(int c, int s) const noexcept { return face_[c * slots_ + s]; }
  /// Index into boundary_faces() of a face, or -1 for an interior face.
  [[nodiscard]] int boundary_of_face(int f) const noexcept { return bface_[f]; }
  [[nodiscard]] const std::vector<BoundaryFace>& boundary_faces() const noexcept { return bfaces_; }
  [[nodiscard]] bool periodic(int d) const noexcept { return periodic_[d]; }

  /// Centre-to-centre distance across slot s (centre-to-face at a boundary) [m].
  [[nodiscard]] double distance(const Grid& g, int c, int s) const noexcept {
    const int d = s / 2, i = g.coord(c, d);
    return (s & 1) ? dist_hi_[d][i] : dist_lo_[d][i];
  }
  /// 1 / distance(g, c, s) [1/m].
  [[nodiscard]] double inv_distance(const Grid& g, int c, int s) const noexcept {
    const int d = s / 2, i = g.coord(c, d);
    return (s & 1) ? inv_dist_hi_[d][i] : inv_dist_lo_[d][i];
  }
  /// Face area over distance across slot s of cell c, the geometric part of a diffusive
  /// coefficient [m].
  [[nodiscard]] double area_over_distance(int c, int s) const noexcept { return aod_[c * slots_ + s]; }
  /// Linear-interpolation weight of cell c at the face of slot s (1 at a boundary).
  [[nodiscard]] double weight(const Grid& g, int c, int s) const noexcept {
    const int d = s / 2, i = g.coord(c, d);
    return (s & 1) ? w_hi_[d][i] : w_lo_[d][i];
  }
  /// A row segment [begin, end) of cells along x whose neighbours across every slot are fluid
  /// cells at c -+ stride(d) (no boundary, solid or periodic wrap): sweeps over them need no
  /// connectivity and run down unit strides.
  struct Run {
    int begin, end;
  };
  [[nodiscard]] const std::vector<Run>& regular_runs() const noexcept { return runs_; }
  /// Every cell in no regular run (solid cells included), ascending.
  [[nodiscard]] const std::vector<int>& irregular_cells() const noexcept { return irregular_; }
  /// Interpolation weights of the low / high face of each cell along axis d (weight(g, c, s) by
  /// the cell's index along d) [-].
  [[nodiscard]] const double* weights_lo(int d) const noexcept { return w_lo_[d].data(); }
  [[nodiscard]] const double* weights_hi(int d) const noexcept { return w_hi_[d].data(); }
  /// A fluid cell used to fix the pressure level when no boundary does (-1 with a pressure outlet).
  [[nodiscard]] int reference_cell() const noexcept { return reference_cell_; }
  [[nodiscard]] int fluid_cells() const noexcept { return fluid_cells_; }

 private:
  /// Inlet k, eps of the sides with k_from = mean: from the side's area-weighted mean speed.
  void set_mean_inlet_k(const Grid& g, const FluidParams& p);

  int slots_;
  std::vector<std::uint8_t> solid_;
  std::vector<int> nb_, face_, bface_;
  std::vector<BoundaryFace> bfaces_;
  std::array<bool, 3> periodic_{};
  std::array<std::vector<double>, 3> dist_lo_, dist_hi_, inv_dist_lo_, inv_dist_hi_, w_lo_, w_hi_;
  std::vector<double> aod_;
  std::vector<Run> runs_;
  std::vector<int> irregular_;
  int reference_cell_ = 0;
  int fluid_cells_ = 0;
};

}  // namespace sluice::fluid
