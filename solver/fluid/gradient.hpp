// Green-Gauss cell gradients on the fluid grid:
//   (grad phi)_P = (1/V_P) sum_f phi_f n_f A_f,
// phi_f linearly interpolated at interior faces and given by the caller at boundary faces.
// Second order on smooth (uniform or smoothly stretched) grids. Units: [phi]/m.
#pragma once

#include <array>

#include "solver/fluid/fields.hpp"
#include "solver/fluid/topology.hpp"

namespace sluice::fluid {

/// grad[d][c] = d phi / d x_d. `boundary_value(bf_index, c)` returns phi on a boundary face.
/// Regular runs (topology.hpp) and the other cells give the same bits as one loop over all cells.
template <class BoundaryValue>
void green_gauss(const Grid& g, const Topology& t, const double* phi, BoundaryValue&& boundary_value,
                 std::array<CellArray, 3>& grad) {
  const int ns = t.slots(), dim = g.dim();
  const auto& runs = t.regular_runs();
  const int nr = static_cast<int>(runs.size());
#pragma omp parallel for schedule(static)
  for (int r = 0; r < nr; ++r) {
    const int b = runs[r].begin, e = runs[r].end;
    const int i0 = g.coord(b, 0);
    for (int d = 0; d < dim; ++d) {
      const int st = g.stride(d);
      double* __restrict out = grad[d].data();
      if (d == 0) {
        // Along the run: the weights and widths change with the cell.
        const double* wl = t.weights_lo(0) + i0;
        const double* wh = t.weights_hi(0) + i0;
        const double* iw = g.inv_widths(0) + i0;
        const double* p = phi + b;
        double* o = out + b;
        for (int k = 0; k < e - b; ++k) {
          const double lo = wl[k] * p[k] + (1.0 - wl[k]) * p[k - 1];
          const double hi = wh[k] * p[k] + (1.0 - wh[k]) * p[k + 1];
          o[k] = (-lo + hi) * iw[k];
        }
      } else {
        const int j = g.coord(b, d);
        const double wl = t.weights_lo(d)[j], wh = t.weights_hi(d)[j], iw = g.inv_width(d, j);
        for (int c = b; c < e; ++c) {
          const double lo = wl * phi[c] + (1.0 - wl) * phi[c - st];
          const double hi = wh * phi[c] + (1.0 - wh) * phi[c + st];
          out[c] = (-lo + hi) * iw;
        }
      }
    }
  }
  const auto& irr = t.irregular_cells();
  const int ni = static_cast<int>(irr.size());
#pragma omp parallel for schedule(static)
  for (int q = 0; q < ni; ++q) {
    const int c = irr[q];
    std::array<double, 3> acc{0, 0, 0};
    if (!t.solid(c)) {
      for (int s = 0; s < ns; ++s) {
        const int d = s / 2;
        const double sign = (s & 1) ? 1.0 : -1.0;
        const int nb = t.neighbour(c, s);
        double phi_f;
        if (nb >= 0) {
          const double w = t.weight(g, c, s);
          phi_f = w * phi[c] + (1.0 - w) * phi[nb];
        } else {
          phi_f = boundary_value(t.boundary_of_face(t.face(c, s)), c);
        }
        acc[d] += sign * phi_f;
      }
      for (int d = 0; d < dim; ++d) acc[d] *= g.inv_width(d, g.coord(c, d));
    }
    for (int d = 0; d < dim; ++d) grad[d][c] = acc[d];
  }
}

}  // namespace sluice::fluid
