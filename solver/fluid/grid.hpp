// Structured Cartesian finite-volume grid, 2D and 3D from one code: the dimension is an index.
//
// Cell (i, j, k) has index c = i + nx (j + ny k); in 2D nz = 1 and the z extent is the slab depth.
// Each axis d has n[d] cells with face coordinates xf[d][0..n[d]] (uniform or stretched) and
// centres midway between faces. Faces normal to d are numbered per direction with i_d in
// [0, n[d]]; a periodic axis maps face n[d] onto face 0. Units: m.
#pragma once

#include <array>
#include <vector>

#include "solver/fluid/fluid_params.hpp"

namespace sluice::fluid {

/// Face coordinates of one axis: n cells on [lo, hi], cell widths in geometric progression.
[[nodiscard]] std::vector<double> make_axis(const AxisParams& a);

class Grid {
 public:
  Grid(int dim, std::array<std::vector<double>, 3> faces);   ///< faces[2] = {0, depth} in 2D
  [[nodiscard]] static Grid from_params(const FluidParams& p);

  [[nodiscard]] int dim() const noexcept { return dim_; }
  [[nodiscard]] int n(int d) const noexcept { return n_[d]; }
  [[nodiscard]] int cells() const noexcept { return cells_; }
  [[nodiscard]] int stride(int d) const noexcept { return stride_[d]; }
  [[nodiscard]] int index(int i, int j, int k) const noexcept { return i + n_[0] * (j + n_[1] * k); }
  /// Index of cell c along axis d.
  [[nodiscard]] int coord(int c, int d) const noexcept { return coord_[d][c]; }

  [[nodiscard]] double face(int d, int i) const noexcept { return xf_[d][i]; }
  [[nodiscard]] double centre(int d, int i) const noexcept { return xc_[d][i]; }
  [[nodiscard]] double width(int d, int i) const noexcept { return xf_[d][i + 1] - xf_[d][i]; }
  [[nodiscard]] double inv_width(int d, int i) const noexcept { return inv_width_[d][i]; }
  [[nodiscard]] const double* inv_widths(int d) const noexcept { return inv_width_[d].data(); }
  [[nodiscard]] Vec3d centre(int c) const noexcept;
  [[nodiscard]] double volume(int c) const noexcept { return volume_[c]; }
  /// Area of the faces of cell c normal to d (the product of the other two widths).
  [[nodiscard]] double area(int c, int d) const noexcept { return area_[d][c]; }
  /// Distance from the centre of cell i (along d) to its low / high face.
  [[nodiscard]] double to_lo(int d, int i) const noexcept { return xc_[d][i] - xf_[d][i]; }
  [[nodiscard]] double to_hi(int d, int i) const noexcept { return xf_[d][i + 1] - xc_[d][i]; }

  /// Number of face slots normal to d (n[d] + 1 per line) and their global numbering.
  [[nodiscard]] int faces(int d) const noexcept { return face_count_[d]; }
  [[nodiscard]] int face_offset(int d) const noexcept { return face_offset_[d]; }
  [[nodiscard]] int total_faces() const noexcept { return face_offset_[2] + face_count_[2]; }
  /// Global id of the face normal to d at index i_d = i (other indices those of cell c).
  [[nodiscard]] int face_id(int c, int d, int i) const noexcept;

  [[nodiscard]] GridShape shape() const noexcept { return {n_[0], n_[1], n_[2]}; }

 private:
  int dim_;
  std::array<int, 3> n_{};
  std::array<int, 3> stride_{};
  int cells_ = 0;
  std::array<std::vector<double>, 3> xf_, xc_, inv_width_;
  // Per cell, computed once: the sweeps read them in every loop.
  std::array<std::vector<int>, 3> coord_;
  std::vector<double> volume_;
  std::array<std::vector<double>, 3> area_;
  std::array<int, 3> face_count_{}, face_offset_{};
};

}  // namespace sluice::fluid
