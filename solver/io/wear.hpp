// Wear map: the eroded wall mass of every logged particle-wall impact (collision_record.hpp),
// by the law of its wall ([erosion] of the case, kernels/erosion), summed per bin of each box
// wall, over the whole run and per snapshot interval; its file wear.h5 and the XDMF index wear.xmf
// (docs/output.md, sections `wear.h5` and `wear.xmf`).
//
// Bins: each box wall (a side on an axis that is not periodic; no z walls in a planar domain) is
// divided along its two tangential axes u < v (x_lo/x_hi: y, z; y_lo/y_hi: x, z; z_lo/z_hi: x, y).
// With a solved fluid the bins are the faces of the fluid cells that touch the wall (a planar
// domain: one bin of the slab depth along z); otherwise each tangential axis of length L is cut
// into max(1, round(L / bin)) equal bins ([erosion] bin; z of a planar domain: one bin).
// An impact belongs to the bin that holds its centre's tangential coordinates (clamped to the
// wall: a centre lies a radius off the wall, inside its extent). Impacts on a CollisionEngine
// extra plane (wall code >= 6) or on a side of [erosion] exclude are counted, not mapped.
// Per impact: E = law(|u|, angle, m, d) with |u| = sqrt(v_n^2 + v_t^2), the record's angle and
// mass, and d = (6 m / (pi rho_p))^(1/3) (spheres; only Oka uses d).
// Rates: eroded mass / bin area / duration [kg/m^2/s] (duration: the simulated time of the run),
// thickness loss = rate / wall_density, in mm per year of 365.25 days.
// Intervals: between consecutive snapshot times t_0 = 0 < t_1 < ... < t_K; an impact at time t is
// in interval k when t_k < t <= t_{k+1} (an impact at t = 0 in the first).
// Determinism: the impacts are summed one after the other in the records' order, which does not
// depend on the thread count (collision_record.hpp), so neither does any sum here.
// Cost: nothing during the run; compute() runs once at the end, linear in the impacts.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "solver/fluid/grid.hpp"
#include "solver/io/case_params.hpp"
#include "solver/io/run_summary.hpp"
#include "solver/particles/collision_record.hpp"
#include "solver/particles/domain.hpp"

namespace sluice {

/// Format version of wear.h5 (root attribute format_version).
inline constexpr int wear_format_version = 1;
/// Seconds in a year of 365.25 days (the thickness rate's year).
inline constexpr double seconds_per_year = 365.25 * 86400.0;

/// Name of box side s (0 x_lo ... 5 z_hi), as the case file writes it.
[[nodiscard]] std::string_view wall_side_name(int side) noexcept;

/// Eroded wall mass [kg] of one impact under `law`, for particles of density rho_p [kg/m^3].
[[nodiscard]] double impact_erosion(const WallErosionLaw& law, const records::WallImpact& r, double rho_p) noexcept;

/// The map of one wall.
struct WallWear {
  int side = 0;                 ///< 0 x_lo ... 5 z_hi
  WallErosionLaw law;
  int axis_u = 0, axis_v = 1;   ///< tangential axes, axis_u < axis_v
  std::vector<double> edges_u, edges_v;   ///< bin edges [m]
  std::vector<double> mass;               ///< eroded mass per bin over the run [kg], index iu + nu iv
  std::vector<std::uint64_t> impacts;     ///< impacts per bin
  std::vector<double> interval_mass;      ///< eroded mass per interval and bin [kg], index b + bins k

  [[nodiscard]] std::size_t nu() const noexcept { return edges_u.size() - 1; }
  [[nodiscard]] std::size_t nv() const noexcept { return edges_v.size() - 1; }
  [[nodiscard]] std::size_t bins() const noexcept { return nu() * nv(); }
  [[nodiscard]] double area(std::size_t b) const noexcept;
  /// Centre of bin b on the wall plane [m].
  [[nodiscard]] Vec3d centre(std::size_t b, const Domain& dom) const noexcept;
  /// The bin that holds position x (clamped to the wall).
  [[nodiscard]] std::size_t bin_of(const Vec3d& x) const noexcept;
};

struct WearMap {
  Domain domain;
  double rho_p = 0.0;                   ///< particle density [kg/m^3]
  double duration = 0.0;                ///< simulated time the rates are averaged over [s]
  std::vector<double> interval_edges;   ///< snapshot times [s], at least {0, duration}
  std::vector<WallWear> walls;          ///< the box walls not excluded, in side order
  std::uint64_t impacts = 0;            ///< impacts mapped onto a box wall
  std::uint64_t other_impacts = 0;      ///< impacts on extra planes and excluded sides (not mapped)

  [[nodiscard]] std::size_t intervals() const noexcept { return interval_edges.size() - 1; }
  /// Bins of every wall, no impacts yet. `grid`: the solved fluid's grid (null: uniform `bin`).
  /// `interval_edges`: increasing times from 0 (fewer than 2: {0, duration}).
  static WearMap empty(const ErosionParams& e, const Domain& dom, const fluid::Grid* grid, double rho_p,
                       double duration, std::vector<double> interval_edges);
  /// Adds the eroded mass of every impact, in order.
  void add(const std::vector<records::WallImpact>& impacts);
  [[nodiscard]] double total_mass() const noexcept;
  /// Rate [kg/m^2/s] and thickness loss [mm/year] of bin b of wall w.
  [[nodiscard]] double rate(const WallWear& w, std::size_t b) const noexcept;
  [[nodiscard]] double thickness_rate(const WallWear& w, std::size_t b) const noexcept;
  /// What summary.txt and summary.json report (the worst bin: the largest thickness rate).
  [[nodiscard]] WearRunSummary summary() const;
};

/// Writes `map` to `file` (wear.h5) atomically (hdf5_writer.hpp's write_file). Throws OutputError.
void write_wear(const std::filesystem::path& file, const WearMap& map);

/// wear.xmf, the XDMF 2 index of wear.h5 for ParaView 5.11: a spatial collection `wear` of one
/// grid per wall (the run's map), and a temporal collection `wear_intervals` of such collections,
/// one per snapshot interval at the time that ends it. Each wall is a structured grid of its bins
/// at the wall's position, one cell layer of no thickness along its normal, so its cells are the
/// bins; 3DCoRectMesh when both tangential axes have equal bins (within 1e-9 of the length), else
/// 3DRectMesh with the edges of wear.h5. `h5_file`: wear.h5's name relative to the .xmf file.
[[nodiscard]] std::string wear_xdmf_text(const WearMap& map, const std::string& h5_file);
/// Writes wear_xdmf_text to `file` atomically. Throws OutputError.
void write_wear_xdmf(const std::filesystem::path& file, const WearMap& map, const std::string& h5_file);

}  // namespace sluice
