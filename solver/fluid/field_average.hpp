// Time averages of the fluid fields over a window [start, end] of simulated time (what
// OpenFOAM's fieldAverage calls the mean): velocity components, pressure, alpha_f and, with
// k-epsilon, k and mu_t.
//
//   <phi> = (1 / (b - a)) int_a^b phi(t) dt,   [a, b] = [start, end] clipped to the run's [0, t_end]
//
// The integral is the trapezoidal rule on the fluid's time levels t_k = min(k dt, t_end): phi is
// taken linear in t between two levels, so a level inside the window weighs dt (dt/2 at each end
// of a window on step boundaries), the part of a step inside a window whose bounds fall between
// levels is integrated exactly, and a field linear in time averages to its value at the window's
// midpoint. Levels whose steps lie outside the window contribute nothing (a bound within 1e-6 dt
// of a level is taken as that level). Keeps the sums and the previous level (two copies of each
// averaged field); nothing is allocated after construction.
// Units: those of the fields (m/s, Pa, -, m^2/s^2, Pa s); times in s.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "solver/fluid/fields.hpp"

namespace sluice {
struct StateArchive;
}

namespace sluice::fluid {

class FluidSolver;

/// The window of a time average [s] (the case file's [fluid.average]).
struct AverageWindow {
  double start = 0.0;
  double end = std::numeric_limits<double>::infinity();   ///< clipped to t_end
};

/// Which averaged field; u, v, w are the velocity components (w only in 3D), k and mu_t only
/// with k-epsilon.
enum class AveragedField : unsigned char { u, v, w, p, alpha_f, k, mu_t };
inline constexpr std::size_t averaged_field_count = 7;

class FieldAverage {
 public:
  /// The averages of `fs`'s fields over `w`, for a run of equal steps `dt` ending at `t_end`.
  FieldAverage(const FluidSolver& fs, AverageWindow w, double dt, double t_end);

  /// Takes the fields of `fs` as those of time level `step` (t = min(step dt, t_end)). Levels
  /// must come in order, 0, 1, 2, ...: level 0 is the initial field.
  void sample(const FluidSolver& fs, std::uint64_t step);

  /// Whether `f` is averaged (the solver has it).
  [[nodiscard]] bool has(AveragedField f) const noexcept { return slot_[static_cast<std::size_t>(f)] >= 0; }
  /// Whether some time of the window has passed: the means exist.
  [[nodiscard]] bool has_data() const noexcept { return weight_ > 0.0; }
  /// The time span averaged so far [s]: [start, min(end, t of the last level)] (meaningful with has_data()).
  [[nodiscard]] double averaged_from() const noexcept { return from_; }
  [[nodiscard]] double averaged_to() const noexcept { return to_; }
  /// The mean of `f` per cell into `out` (resized to the cell count). Requires has(f) and has_data().
  void mean(AveragedField f, CellArray& out) const;
  /// The mean velocity, the solver's u layout (components beyond dim empty).
  [[nodiscard]] std::array<CellArray, 3> mean_velocity() const;
  /// The sums so far into / from a checkpoint (solver/checkpoint_state.cpp). load_state expects an object
  /// built from the same case, whose window may end elsewhere if the checkpoint lies inside both
  /// (a raised t_end), and `fs` loaded from the same checkpoint; it throws CheckpointError on a
  /// missing or mis-sized entry.
  void save_state(StateArchive& a) const;
  void load_state(const StateArchive& a, const FluidSolver& fs);

 private:
  /// The solver's arrays of the averaged fields, in slot order.
  [[nodiscard]] std::array<const CellArray*, averaged_field_count> sources(const FluidSolver& fs) const;
  [[nodiscard]] double level_time(std::uint64_t k) const noexcept;

  AverageWindow window_;
  double dt_, t_end_;
  std::array<int, averaged_field_count> slot_{};   ///< slot of each field, -1 when not averaged
  std::size_t slots_ = 0;
  std::array<CellArray, averaged_field_count> sum_, last_;   ///< int phi dt so far; phi of the previous level
  std::uint64_t next_ = 0;      ///< the level sample() expects
  bool have_last_ = false;      ///< last_ holds the previous level
  double weight_ = 0.0;         ///< time integrated so far [s]
  double from_ = 0.0, to_ = 0.0;
};

}  // namespace sluice::fluid
