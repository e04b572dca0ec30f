// Transfer: particle <-> cell weights of the four-way coupling, used both ways.
//
//   interpolation (cell -> particle):  phi_i = sum_c w_ic phi_c
//   deposition    (particle -> cell):  q_c  += sum_i w_ic q_i
// with one set of weights w_ic per particle step, so the momentum the fluid receives is exactly
// what the particles lose (sum_c w_ic = 1 for every particle i, to round-off), and deposition is
// the transpose (adjoint) of interpolation: sum_c phi_c dep(q)_c = sum_i q_i interp(phi)_i.
//
// Weights (kernels/coupling/tent_kernel.hpp): w_ic = prod_d w_d(x_i[d], cell c's interval on d),
// the product of the 1D tent-kernel masses of half-width h in the cell's extent along each axis;
// faces are looked up (bucket table, then a short walk), so stretched grids are fine. Along an axis:
//  - a non-periodic end folds back (mirrors) the part of the kernel sticking out of the grid: the
//    mirror image of the tent about the end face is added, so the 1D weights sum to 1 and stay
//    continuous; with h longer than the axis the images repeat (method of images on [lo, hi]).
//    Why a mirror and not a renormalised truncated kernel: interpolation then reads the field's
//    even (zero-gradient) extension across the wall, and deposition gives the wall cells what the
//    particle and its mirror image would, as at a symmetry plane; the kernel's shape inside the
//    domain is not inflated;
//  - a periodic axis (Topology::periodic) wraps the kernel around;
//  - in 2D the z axis has one cell and weight 1.
// Solid cells (Topology::solid) get weight 0 and the particle's other weights are renormalised to
// sum 1. A particle whose kernel puts no mass on any fluid cell (it is inside an obstacle: a bug
// elsewhere) puts weight 1 on the nearest fluid cell (centre distance, periodic minimum image,
// lowest index on a tie; its other entries keep weight 0) and is counted in stranded(): this keeps
// the exchange exact instead of throwing from inside an OpenMP loop and aborting a long run; the
// caller decides whether to report or stop.
// Positions outside a non-periodic axis (should not happen: the walls keep particles in) are
// clamped onto the end face; on a periodic axis any image is accepted.
//
// Storage: particle-major CSR (cell index, weight per entry) for interpolation, and its transpose,
// cell-major with the entries of a cell in particle order, built by a stable counting sort with a
// fixed chunking, so deposition sums each cell's contributions in particle-index order: bitwise the
// same result for any thread count. The transpose serves the parallel deposition (built by update()
// from kParallelParticles on, else by the first deposit() that needs it); a serial deposit_many
// scatters in particle order instead, which adds each cell's terms in the same order. Entries on solid cells are kept with weight exactly 0 (the
// particle's entry count is then known before its weights are). Buffers only grow: once an
// update has seen the largest particle and entry counts (and thread count), no call allocates.
// Units: positions and h in m; weights dimensionless; fields and values in any unit.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "solver/fluid/fields.hpp"
#include "solver/fluid/grid.hpp"
#include "solver/fluid/topology.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice::coupling {

/// Below this many particles the transfer's sweeps (and the coupler's cell loops that go with them)
/// stay serial: the results do not depend on it, and a team costs more than the work. Measured on
/// the seed scene (3100 particles, 6000 cells, two threads): parallel sweeps doubled the
/// coupling's time (1.23 s against 0.63 s serial); no larger scene has been measured.
inline constexpr std::size_t kParallelParticles = 32'768;

/// Per-particle weights over the fluid cells (the product of 1D tent-kernel cell masses per axis).
class Transfer {
 public:
  /// grid/topology: the fluid's (solver/fluid/grid.hpp, topology.hpp); what is needed is copied, so
  /// neither must outlive the Transfer. half_width: kernel half-width h [m] (> 0, finite), the same
  /// along every in-plane axis; in 2D (grid.dim()==2) the z axis has one cell and weight 1.
  Transfer(const fluid::Grid& grid, const fluid::Topology& topo, double half_width);

  /// Recomputes the weights for the particles' current positions (call once per particle step,
  /// after the drift).
  void update(const ParticleStore& s);
  /// Interpolation: out[i] = sum_c w_ic field[c] for each particle i (out resized to s.size());
  /// out is a std::vector<double> or a store array (DoubleArray).
  template <class Vec>
  void interpolate(const fluid::CellArray& field, Vec& out) const {
    out.resize(size());
    interpolate_to(field, out.data());
  }
  /// The same into out[0 .. size()).
  void interpolate_to(const fluid::CellArray& field, double* out) const;
  /// Interpolation of up to kMaxFields fields in one sweep over the weights: out[k][i] =
  /// sum_c w_ic field[k][c], each sum in the same order as interpolate_to (the same bits).
  static constexpr int kMaxFields = 4;
  void interpolate_many(const fluid::CellArray* const* field, double* const* out, int m) const;
  /// Deposition: cell[c] += sum_i w_ic value[i] (value has size() entries, cell has grid cells).
  /// Deterministic: each cell's contributions are summed in particle-index order, then added, so
  /// the result is bitwise the same for any thread count.
  void deposit(const double* value, fluid::CellArray& cell) const;
  /// Deposition of up to kMaxFields values in one sweep: cell[k][c] = sum_i w_ic value[k][i] (the
  /// cells are overwritten; bitwise deposit() into zeroed cells). Below kParallelParticles it
  /// scatters in particle order and needs no transpose.
  void deposit_many(const double* const* value, fluid::CellArray* const* cell, int m) const;

  /// Number of (particle, cell) weight entries, bytes held (for memory reports).
  [[nodiscard]] std::size_t entries() const noexcept { return cell_.size(); }
  [[nodiscard]] std::size_t bytes() const noexcept;

  // Additions (not needed by the time loop; for diagnostics and tests).
  /// Number of particles of the last update().
  [[nodiscard]] std::size_t size() const noexcept { return begin_.empty() ? 0 : begin_.size() - 1; }
  [[nodiscard]] double half_width() const noexcept { return h_; }
  /// Cells and weights of particle i (same length; weights sum to 1; solid cells weight 0).
  [[nodiscard]] std::span<const int> cells(std::size_t i) const noexcept {
    return {cell_.data() + begin_[i], begin_[i + 1] - begin_[i]};
  }
  [[nodiscard]] std::span<const double> weights(std::size_t i) const noexcept {
    return {w_.data() + begin_[i], begin_[i + 1] - begin_[i]};
  }
  /// Particles of the last update() whose whole kernel support was solid (weight 1 put on the
  /// nearest fluid cell instead).
  [[nodiscard]] std::size_t stranded() const noexcept { return stranded_; }

 private:
  /// The cells one axis of a particle's kernel touches: `count` consecutive (unwrapped on a
  /// periodic axis, taken modulo n there) cells from `first`; x is the clamped / wrapped position.
  struct AxisRun {
    double x;
    long first;
    long last;   ///< unwrapped cell holding x + h (periodic; may be >= first + count)
    int count;
  };
  [[nodiscard]] AxisRun axis_run(int d, double x) const noexcept;
  /// Fills the run's cell indices along d and their 1D weights (folded or wrapped).
  void axis_weights(int d, const AxisRun& r, int* cell, double* w) const noexcept;
  [[nodiscard]] int cell_of(int d, double s) const noexcept;            ///< cell holding s, clamped
  [[nodiscard]] int nearest_fluid(const Vec3d& x) const noexcept;
  /// The cell-major transpose of the weights (built by update() for a parallel deposition, else
  /// on the first deposit() after it).
  void build_transpose() const;
  template <int M>
  void interpolate_fixed(const double* const* f, double* const* out) const;
  template <int M>
  void deposit_fixed(const double* const* v, double* const* out) const;

  int dim_;
  double h_;
  std::array<int, 3> n_{}, stride_{};
  std::array<bool, 3> periodic_{};
  std::array<std::vector<double>, 3> xf_;   // face coordinates per axis
  // Cell lookup per axis: the axis cut into equal buckets, each naming the cell that holds its
  // low edge; a query starts there and walks the few faces to its cell (a stretched axis needs
  // no binary search, whose mispredicted branches dominated update()).
  std::array<std::vector<int>, 3> bucket_;
  std::array<double, 3> bucket_scale_{};    // buckets per metre
  std::vector<std::uint8_t> solid_;         // per cell
  int cells_ = 0;

  std::vector<std::size_t> begin_;   // particle -> first entry (size n + 1)
  std::vector<int> cell_;            // entry -> cell
  std::vector<double> w_;            // entry -> weight
  // The transpose (mutable: built on demand by the const deposit()).
  mutable std::vector<std::size_t> cbegin_;  // cell -> first transposed entry (size cells + 1)
  mutable std::vector<std::uint32_t> tp_;    // transposed entry -> particle
  mutable std::vector<double> tw_;           // transposed entry -> weight
  mutable std::vector<std::uint32_t> counts_;  // per-chunk histograms (chunks x cells)
  mutable bool transposed_ = false;
  std::vector<AxisRun> runs_;        // per particle and axis (3 n): pass 1's runs, reused by pass 2
  std::vector<int> scratch_cell_;    // per-thread 1D cells (threads x sum n[d])
  std::vector<double> scratch_w_;    // per-thread 1D weights
  std::size_t stranded_ = 0;
};

}  // namespace sluice::coupling
