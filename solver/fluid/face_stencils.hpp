// The convective face stencils of the grid, oriented both ways and reduced to a scheme's weights
// once per run (kernels/fluid/face_interpolation.hpp): a sweep's face value is then a few
// multiplications, with no geometry and no division.
//
// Face of slot s of cell c, neighbour nb, outward mass flux Fo: for Fo >= 0 the upwind cell is c,
// the downwind nb and the far-upwind node the cell behind c (slot s ^ 1); for Fo < 0 the upwind
// cell is nb and the far-upwind node the cell beyond nb (its slot s). Signed distances from the
// face: s_u = -(distance from the upwind centre), s_d = +(distance to the downwind centre),
// s_uu = s_u - (upwind cell's centre-to-centre distance to the far node, or centre-to-face for an
// inlet face serving as the far node). Units: m.
#pragma once

#include <cstddef>
#include <vector>

#include "kernels/fluid/face_interpolation.hpp"
#include "solver/fluid/topology.hpp"

namespace sluice::fluid {

template <class Scheme>
class FaceStencils {
 public:
  struct Oriented {
    int uu;   ///< far-upwind cell (>= 0); -1: none; <= -2: inlet boundary face number -2 - uu
    typename Scheme::Weights w;
  };

  FaceStencils() = default;
  /// inlet_far_upwind: where the upwind cell's far side is an inlet, the inlet face (its
  /// prescribed value, half a cell upstream) is the far-upwind node.
  FaceStencils(const Grid& g, const Topology& t, bool inlet_far_upwind) : slots_(t.slots()) {
    if constexpr (!Scheme::deferred) return;
    const int n = g.cells();
    e_.assign(static_cast<std::size_t>(n) * slots_ * 2, Oriented{-1, {}});
    for (int c = 0; c < n; ++c) {
      if (t.solid(c)) continue;
      for (int s = 0; s < slots_; ++s) {
        const int nb = t.neighbour(c, s);
        if (nb < 0) continue;
        const double w = t.weight(g, c, s), dist = t.distance(g, c, s);
        for (int side = 0; side < 2; ++side) {
          const bool outward = side == 0;
          const int up = outward ? c : nb, far_slot = outward ? (s ^ 1) : s;
          const double s_u = outward ? -(1.0 - w) * dist : -w * dist;
          const double s_d = outward ? w * dist : (1.0 - w) * dist;
          int uu = t.neighbour(up, far_slot);
          bool has_uu = uu >= 0;
          double s_uu = has_uu ? s_u - t.distance(g, up, far_slot) : 0.0;
          if (!has_uu && inlet_far_upwind) {
            const int bi = t.boundary_of_face(t.face(up, far_slot));
            if (bi >= 0 && t.boundary_faces()[bi].kind == BoundaryKind::inlet) {
              uu = -2 - bi;
              has_uu = true;
              s_uu = s_u - t.distance(g, up, far_slot);   // centre-to-face at a boundary
            }
          }
          e_[index(c, s, outward)] = Oriented{has_uu ? uu : -1, Scheme::weights(s_uu, s_u, s_d, has_uu)};
        }
      }
    }
  }

  /// The stencil of the face of slot s of cell c (an interior face) for outward flux >= 0 or < 0.
  [[nodiscard]] const Oriented& at(int c, int s, bool outward) const noexcept { return e_[index(c, s, outward)]; }

 private:
  [[nodiscard]] std::size_t index(int c, int s, bool outward) const noexcept {
    return (static_cast<std::size_t>(c) * slots_ + s) * 2 + (outward ? 0 : 1);
  }
  int slots_ = 0;
  std::vector<Oriented> e_;
};

}  // namespace sluice::fluid
