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
template <class BoundaryValue>
void green_gauss(const Grid& g, const Topology& t, const double* phi, BoundaryValue&& boundary_value,
                 std::array<CellArray, 3>& grad) {
  const int n = g.cells(), ns = t.slots(), dim = g.dim();
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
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
