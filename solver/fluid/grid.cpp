// Structured Cartesian grid: axes, numbering of cells and faces (see grid.hpp).
#include "solver/fluid/grid.hpp"

#include <cmath>
#include <stdexcept>

namespace sluice::fluid {

std::vector<double> make_axis(const AxisParams& a) {
  if (a.n < 1 || !(a.hi > a.lo) || !(a.growth > 0.0)) throw std::invalid_argument("fluid grid: bad axis");
  std::vector<double> w(static_cast<std::size_t>(a.n));
  if (a.two_sided) {
    // Widths grow by `growth` from both ends towards the middle (symmetric clustering).
    for (int i = 0; i < a.n; ++i) w[i] = std::pow(a.growth, std::min(i, a.n - 1 - i));
  } else {
    for (int i = 0; i < a.n; ++i) w[i] = std::pow(a.growth, i);
  }
  double sum = 0.0;
  for (double x : w) sum += x;
  std::vector<double> f(static_cast<std::size_t>(a.n) + 1);
  f[0] = a.lo;
  double acc = 0.0;
  for (int i = 0; i < a.n; ++i) {
    acc += w[i];
    f[i + 1] = a.lo + (a.hi - a.lo) * acc / sum;
  }
  f[a.n] = a.hi;   // exact end point, whatever the rounding of the running sum
  return f;
}

Grid::Grid(int dim, std::array<std::vector<double>, 3> faces) : dim_(dim), xf_(std::move(faces)) {
  if (dim != 2 && dim != 3) throw std::invalid_argument("fluid grid: dim must be 2 or 3");
  for (int d = 0; d < 3; ++d) {
    n_[d] = static_cast<int>(xf_[d].size()) - 1;
    if (n_[d] < 1) throw std::invalid_argument("fluid grid: an axis needs at least one cell");
    xc_[d].resize(n_[d]);
    for (int i = 0; i < n_[d]; ++i) xc_[d][i] = 0.5 * (xf_[d][i] + xf_[d][i + 1]);
    inv_width_[d].resize(n_[d]);
    for (int i = 0; i < n_[d]; ++i) inv_width_[d][i] = 1.0 / width(d, i);
  }
  if (dim == 2 && n_[2] != 1) throw std::invalid_argument("fluid grid: 2D needs one cell along z");
  stride_ = {1, n_[0], n_[0] * n_[1]};
  cells_ = n_[0] * n_[1] * n_[2];
  for (int d = 0; d < 3; ++d) {
    coord_[d].resize(static_cast<std::size_t>(cells_));
    area_[d].resize(static_cast<std::size_t>(cells_));
    for (int c = 0; c < cells_; ++c) coord_[d][c] = (c / stride_[d]) % n_[d];
  }
  volume_.resize(static_cast<std::size_t>(cells_));
  for (int c = 0; c < cells_; ++c) {
    volume_[c] = width(0, coord(c, 0)) * width(1, coord(c, 1)) * width(2, coord(c, 2));
    for (int d = 0; d < 3; ++d) {
      double a = 1.0;
      for (int e = 0; e < 3; ++e)
        if (e != d) a *= width(e, coord(c, e));
      area_[d][c] = a;
    }
  }
  int off = 0;
  for (int d = 0; d < 3; ++d) {
    std::array<int, 3> m = n_;
    m[d] += 1;
    face_count_[d] = m[0] * m[1] * m[2];
    face_offset_[d] = off;
    off += face_count_[d];
  }
}

Grid Grid::from_params(const FluidParams& p) {
  std::array<std::vector<double>, 3> f;
  for (int d = 0; d < p.dim; ++d) f[d] = make_axis(p.axes[d]);
  if (p.dim == 2) f[2] = {0.0, p.depth};
  return Grid(p.dim, std::move(f));
}

Vec3d Grid::centre(int c) const noexcept {
  return {xc_[0][coord(c, 0)], xc_[1][coord(c, 1)], xc_[2][coord(c, 2)]};
}

int Grid::face_id(int c, int d, int i) const noexcept {
  std::array<int, 3> ijk{coord(c, 0), coord(c, 1), coord(c, 2)};
  ijk[d] = i;
  std::array<int, 3> m = n_;
  m[d] += 1;
  return face_offset_[d] + ijk[0] + m[0] * (ijk[1] + m[1] * ijk[2]);
}

}  // namespace sluice::fluid
