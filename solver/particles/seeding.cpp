// Seeding of the initial particles: see seeding.hpp for the methods and their limits.
#include "solver/particles/seeding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <fmt/format.h>

namespace sluice::seeding {

namespace {

/// Range of allowed centre coordinates on one axis. `whole` marks a periodic axis whose region is
/// the whole domain: centres anywhere in [lo, hi), no wall margin.
struct AxisRange {
  double lo = 0.0, hi = 0.0;
  bool whole = false;
};

AxisRange centre_range(const Domain& dom, const Vec3d& rlo, const Vec3d& rhi, int k, double radius) {
  if (dom.planar && k == 2) {
    const double mid = 0.5 * (dom.lo.z + dom.hi.z);
    return {mid, mid, false};
  }
  const double lo = std::max(rlo[k], dom.lo[k]);
  const double hi = std::min(rhi[k], dom.hi[k]);
  if (dom.periodic(k) && lo <= dom.lo[k] && hi >= dom.hi[k]) return {dom.lo[k], dom.hi[k], true};
  return {lo + radius, hi - radius, false};
}

/// The random stream of one source: mt19937_64 with our fixed mapping to doubles.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  double uniform() { return uniform01(gen_()); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Isotropic unit vector (in the x-y plane when planar).
  Vec3d direction(bool planar) {
    const double phi = 2.0 * std::numbers::pi * uniform();
    if (planar) return {std::cos(phi), std::sin(phi), 0.0};
    const double z = 2.0 * uniform() - 1.0;
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {s * std::cos(phi), s * std::sin(phi), z};
  }

 private:
  std::mt19937_64 gen_;
};

Vec3d velocity_of(const VelocitySpec& v, Rng& rng, bool planar) {
  // velocity = "inlet": at rest here; the scene sets the inlet-profile velocity after seeding.
  if (v.from_inlet) return {};
  if (v.random_speed == 0.0) return v.mean;
  return v.mean + v.random_speed * rng.direction(planar);
}

double diameter_of(const DiameterSpec& d, Rng& rng) {
  return d.d_max > d.d_min ? rng.uniform(d.d_min, d.d_max) : d.d_min;
}

/// Uniform grid of cells at least as wide as the largest diameter, as a linked list per cell, for
/// the overlap test of a trial centre against every particle placed so far.
class OverlapGrid {
 public:
  OverlapGrid(const Domain& dom, double d_max, std::size_t n_expected) : dom_(dom) {
    const int dims = dom.planar ? 2 : 3;
    double measure = 1.0;
    for (int k = 0; k < dims; ++k) measure *= dom.length(k);
    // Cells no smaller than d_max (so contacts are between neighbour cells) and no more numerous
    // than about the particles (so a sparse scene does not allocate a huge grid).
    const double sparse = std::pow(measure / static_cast<double>(n_expected + 1), 1.0 / dims);
    const double h = std::max(d_max, sparse);
    for (int k = 0; k < 3; ++k) {
      n_[k] = (k < dims) ? std::max<long>(1, static_cast<long>(std::floor(dom.length(k) / h))) : 1;
      inv_w_[k] = static_cast<double>(n_[k]) / dom.length(k);
    }
    head_.assign(static_cast<std::size_t>(n_[0] * n_[1] * n_[2]), -1);
  }

  void insert(const ParticleStore& s, std::size_t i) {
    const std::size_t c = flat(cell_of(s.position(i)));
    if (next_.size() <= i) next_.resize(i + 1, -1);
    next_[i] = head_[c];
    head_[c] = static_cast<long>(i);
  }

  /// Index of a stored particle overlapping a sphere at x with radius r, or -1.
  [[nodiscard]] long overlapping(const ParticleStore& s, const Vec3d& x, double r) const {
    const std::array<long, 3> c = cell_of(x);
    // Cells to visit per axis: the neighbours -1..+1, wrapped on periodic axes; a periodic axis
    // of fewer than 3 cells is visited whole (so no cell is visited twice).
    std::array<std::array<long, 3>, 3> visit{};
    std::array<int, 3> nv{};
    for (int k = 0; k < 3; ++k) {
      if (dom_.periodic(k) && n_[k] < 3) {
        for (long j = 0; j < n_[k]; ++j) visit[k][nv[k]++] = j;
      } else {
        for (long j = c[k] - 1; j <= c[k] + 1; ++j) {
          if (j >= 0 && j < n_[k]) visit[k][nv[k]++] = j;
          else if (dom_.periodic(k)) visit[k][nv[k]++] = (j + n_[k]) % n_[k];
        }
      }
    }
    for (int ia = 0; ia < nv[0]; ++ia)
      for (int ib = 0; ib < nv[1]; ++ib)
        for (int ic = 0; ic < nv[2]; ++ic)
          for (long j = head_[flat({visit[0][ia], visit[1][ib], visit[2][ic]})]; j >= 0; j = next_[static_cast<std::size_t>(j)]) {
            const auto jj = static_cast<std::size_t>(j);
            const double sigma = r + 0.5 * s.d[jj];
            if (norm2(dom_.separation(x, s.position(jj))) < sigma * sigma) return j;
          }
    return -1;
  }

 private:
  [[nodiscard]] std::array<long, 3> cell_of(const Vec3d& x) const {
    std::array<long, 3> c{};
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp(static_cast<long>(std::floor((x[k] - dom_.lo[k]) * inv_w_[k])), 0L, n_[k] - 1);
    return c;
  }
  [[nodiscard]] std::size_t flat(const std::array<long, 3>& c) const {
    return static_cast<std::size_t>((c[2] * n_[1] + c[1]) * n_[0] + c[0]);
  }

  const Domain& dom_;
  std::array<long, 3> n_{};
  std::array<double, 3> inv_w_{};
  std::vector<long> head_;
  std::vector<long> next_;
};

/// Shared state while placing: store, grid, id counter, domain.
struct Placer {
  ParticleStore& store;
  OverlapGrid grid;
  const Domain& dom;
  std::uint64_t next_id;

  void add(const Vec3d& x, const Vec3d& v, double d) {
    const Vec3d p = dom.wrap(x);
    Vec3d vel = v;
    if (dom.planar) vel.z = 0.0;
    store.push_back(next_id++, p, vel, d);
    grid.insert(store, store.size() - 1);
  }
  /// Whether a sphere at x fits: inside the walls and overlapping nothing placed.
  [[nodiscard]] std::string misfit(const Vec3d& x, double d) const {
    const double r = 0.5 * d;
    for (int k = 0; k < 3; ++k) {
      if (dom.planar && k == 2) continue;
      if (dom.periodic(k)) continue;
      if (x[k] - r < dom.lo[k] || x[k] + r > dom.hi[k])
        return fmt::format("sticks out of the domain on axis {}", "xyz"[k]);
    }
    const Vec3d p = dom.wrap(x);
    const long j = grid.overlapping(store, p, r);
    if (j >= 0)
      return fmt::format("overlaps particle id {}", store.id[static_cast<std::size_t>(j)]);
    return {};
  }
};

Vec3d planar_z(const Domain& dom, Vec3d x) {
  if (dom.planar) x.z = 0.5 * (dom.lo.z + dom.hi.z);
  return x;
}

void place(Placer& pl, const RandomSource& src, const std::string& origin) {
  Rng rng(src.seed);
  std::vector<double> diam(src.count);
  for (double& d : diam) d = diameter_of(src.diameter, rng);
  // Largest first: big spheres find room more easily in an empty region.
  std::sort(diam.begin(), diam.end(), std::greater<>());
  // Consecutive failed trials after which the region is declared full. Far above what a fraction
  // below rsa_limit_3d needs (measured: under 1e3), far below a hang.
  constexpr std::size_t max_trials = 200000;
  for (std::size_t n = 0; n < src.count; ++n) {
    const double d = diam[n];
    std::array<AxisRange, 3> ax;
    for (int k = 0; k < 3; ++k) ax[k] = centre_range(pl.dom, src.lo, src.hi, k, 0.5 * d);
    bool placed = false;
    for (std::size_t trial = 0; trial < max_trials && !placed; ++trial) {
      Vec3d x;
      for (int k = 0; k < 3; ++k) x[k] = ax[k].lo == ax[k].hi ? ax[k].lo : rng.uniform(ax[k].lo, ax[k].hi);
      if (pl.grid.overlapping(pl.store, planar_z(pl.dom, x), 0.5 * d) < 0) {
        pl.add(planar_z(pl.dom, x), Vec3d{}, d);
        placed = true;
      }
    }
    if (!placed)
      throw SeedingError(fmt::format(
          "{}: random placement gave up on particle {} of {} after {} trials: the region is too "
          "full for random sequential addition; use kind = \"lattice\" (with jitter) for dense packings",
          origin, n + 1, src.count, max_trials));
  }
  // Velocities after positions, from the same stream: a source's positions do not depend on
  // whether it has a random speed.
  const std::size_t first = pl.store.size() - src.count;
  for (std::size_t i = first; i < pl.store.size(); ++i) {
    Vec3d v = velocity_of(src.velocity, rng, pl.dom.planar);
    if (pl.dom.planar) v.z = 0.0;
    pl.store.set_velocity(i, v);
  }
}

/// Sites of a lattice source, in fill order (x fastest, then z, then y), and the free gap per axis.
struct Lattice {
  std::vector<Vec3d> sites;
  Vec3d gap{};
};

Lattice lattice_sites(const LatticeSource& src, const Domain& dom) {
  Lattice lat;
  const double pitch = src.spacing > 0.0 ? src.spacing : default_lattice_pitch * src.diameter.d_max;
  std::array<std::vector<double>, 3> coord;
  for (int k = 0; k < 3; ++k) {
    const AxisRange r = centre_range(dom, src.lo, src.hi, k, 0.5 * src.diameter.d_max);
    if (dom.planar && k == 2) {
      coord[k] = {r.lo};
      continue;
    }
    if (r.whole) {
      // Whole periodic axis: n sites at equal pitch L/n >= pitch, so the wrap keeps the pitch too.
      const long n = static_cast<long>(std::floor((r.hi - r.lo) / pitch));
      const double a = n > 0 ? (r.hi - r.lo) / static_cast<double>(n) : 0.0;
      for (long i = 0; i < n; ++i) coord[k].push_back(r.lo + (static_cast<double>(i) + 0.5) * a);
      lat.gap[k] = a - src.diameter.d_max;
    } else if (r.hi >= r.lo) {
      const long n = static_cast<long>(std::floor((r.hi - r.lo) / pitch)) + 1;
      const double start = r.lo + 0.5 * ((r.hi - r.lo) - static_cast<double>(n - 1) * pitch);
      for (long i = 0; i < n; ++i) coord[k].push_back(start + static_cast<double>(i) * pitch);
      lat.gap[k] = pitch - src.diameter.d_max;
    }
  }
  lat.sites.reserve(coord[0].size() * coord[1].size() * coord[2].size());
  for (double y : coord[1])
    for (double z : coord[2])
      for (double x : coord[0]) lat.sites.push_back({x, y, z});
  return lat;
}

void place(Placer& pl, const LatticeSource& src, const std::string& origin) {
  Rng rng(src.seed);
  const Lattice lat = lattice_sites(src, pl.dom);
  const std::size_t n = src.count == 0 ? lat.sites.size() : src.count;
  if (n > lat.sites.size())
    throw SeedingError(fmt::format("{}: the lattice has only {} sites, {} requested", origin,
                                   lat.sites.size(), n));
  for (std::size_t i = 0; i < n; ++i) {
    const double d = diameter_of(src.diameter, rng);
    Vec3d x = lat.sites[i];
    for (int k = 0; k < 3; ++k) {
      if (pl.dom.planar && k == 2) continue;
      // Shift within +-jitter*gap/2: neighbours stay at least pitch - gap = d_max apart.
      const double amp = 0.5 * src.jitter * std::max(0.0, lat.gap[k]);
      if (amp > 0.0) x[k] += rng.uniform(-amp, amp);
      const AxisRange r = centre_range(pl.dom, src.lo, src.hi, k, 0.5 * d);
      if (!r.whole) x[k] = std::clamp(x[k], r.lo, r.hi);
    }
    const std::string why = pl.misfit(x, d);
    if (!why.empty())
      throw SeedingError(fmt::format("{}: lattice site {} at ({:.6g}, {:.6g}, {:.6g}) {}", origin, i,
                                     x.x, x.y, x.z, why));
    pl.add(x, velocity_of(src.velocity, rng, pl.dom.planar), d);
  }
}

void place(Placer& pl, const LineSource& src, const std::string& origin) {
  Rng rng(src.seed);
  for (std::size_t i = 0; i < src.count; ++i) {
    const Vec3d x = planar_z(pl.dom, line_position(src, i));
    const std::string why = pl.misfit(x, src.diameter);
    if (!why.empty())
      throw SeedingError(fmt::format("{}: particle {} of the line at ({:.6g}, {:.6g}, {:.6g}) {}", origin,
                                     i, x.x, x.y, x.z, why));
    pl.add(x, velocity_of(src.velocity, rng, pl.dom.planar), src.diameter);
  }
}

void place(Placer& pl, const ListSource& src, const std::string& origin) {
  for (std::size_t i = 0; i < src.positions.size(); ++i) {
    const Vec3d x = planar_z(pl.dom, src.positions[i]);
    const double d = src.diameters[i];
    const std::string why = pl.misfit(x, d);
    if (!why.empty())
      throw SeedingError(fmt::format("{}: particle {} of the list at ({:.6g}, {:.6g}, {:.6g}) {}", origin,
                                     i, x.x, x.y, x.z, why));
    pl.add(x, src.velocities.empty() ? Vec3d{} : src.velocities[i], d);
  }
}

double mean_power(const DiameterSpec& d, int p) {
  // E[d^p] for d uniform in [d_min, d_max]: (b^(p+1) - a^(p+1)) / ((p+1)(b - a)).
  if (!(d.d_max > d.d_min)) return std::pow(d.d_min, p);
  return (std::pow(d.d_max, p + 1) - std::pow(d.d_min, p + 1)) / ((p + 1) * (d.d_max - d.d_min));
}

}  // namespace

Vec3d line_position(const LineSource& src, std::size_t i) {
  const double f = src.count > 1 ? static_cast<double>(i) / static_cast<double>(src.count - 1) : 0.0;
  const Vec3d x = src.from + f * (src.to - src.from);
  return i % 2 == 1 ? x + src.stagger : x;
}

double line_min_separation(const LineSource& src) {
  if (src.count < 2) return std::numeric_limits<double>::infinity();
  const Vec3d step = (1.0 / static_cast<double>(src.count - 1)) * (src.to - src.from);
  const double h = norm(step);
  // Particles i and i + k (k >= 1) are k step apart for even k, k step -+ stagger for odd k
  // (sign by the parity of i). |k step +- s| >= k h - |s| exceeds the k = 1 distance h + |s|
  // once k > 2 |s| / h + 1, so the k below that bound (and k = 2) decide.
  const double s = norm(src.stagger);
  const double k_bound = h > 0.0 ? std::min(static_cast<double>(src.count - 1), 2.0 * s / h + 2.0)
                                 : static_cast<double>(std::min<std::size_t>(src.count - 1, 2));
  const auto k_max = static_cast<std::size_t>(std::ceil(k_bound));
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k <= k_max; ++k) {
    const Vec3d a = static_cast<double>(k) * step;
    if (k % 2 == 0) {
      best = std::min(best, norm(a));
    } else {
      best = std::min(best, norm(a + src.stagger));                      // i even (i = 0 exists)
      if (k + 2 <= src.count) best = std::min(best, norm(a - src.stagger));   // i odd: needs i + k <= count - 1
    }
  }
  return best;
}

double requested_fraction(const RandomSource& src, bool planar) {
  const Vec3d ext = src.hi - src.lo;
  const double n = static_cast<double>(src.count);
  if (planar) return n * std::numbers::pi / 4.0 * mean_power(src.diameter, 2) / (ext.x * ext.y);
  return n * std::numbers::pi / 6.0 * mean_power(src.diameter, 3) / (ext.x * ext.y * ext.z);
}

std::size_t lattice_capacity(const LatticeSource& src, const Domain& domain) {
  // Counted per axis as lattice_sites places them, without building the sites: a region much
  // larger than the pitch has more sites than memory holds (the parser asks before seeding).
  const double pitch = src.spacing > 0.0 ? src.spacing : default_lattice_pitch * src.diameter.d_max;
  double sites = 1.0;
  for (int k = 0; k < 3; ++k) {
    const AxisRange r = centre_range(domain, src.lo, src.hi, k, 0.5 * src.diameter.d_max);
    if (domain.planar && k == 2) continue;
    if (r.whole) sites *= std::floor((r.hi - r.lo) / pitch);
    else if (r.hi >= r.lo) sites *= std::floor((r.hi - r.lo) / pitch) + 1.0;
    else sites = 0.0;
  }
  constexpr double most = 9.0e18;   // below 2^63: the cast is exact enough and defined
  return sites < most ? static_cast<std::size_t>(sites) : static_cast<std::size_t>(most);
}

std::size_t particle_count(const std::vector<InitSource>& sources, const Domain& domain) {
  std::size_t n = 0;
  for (const InitSource& s : sources)
    n += std::visit(
        [&](const auto& src) -> std::size_t {
          using T = std::decay_t<decltype(src)>;
          if constexpr (std::is_same_v<T, ListSource>) return src.positions.size();
          else if constexpr (std::is_same_v<T, LatticeSource>)
            return src.count == 0 ? lattice_capacity(src, domain) : src.count;
          else return src.count;
        },
        s.how);
  return n;
}

double max_diameter(const std::vector<InitSource>& sources) {
  double d = 0.0;
  for (const InitSource& s : sources)
    std::visit(
        [&](const auto& src) {
          using T = std::decay_t<decltype(src)>;
          if constexpr (std::is_same_v<T, ListSource>) {
            for (double di : src.diameters) d = std::max(d, di);
          } else if constexpr (std::is_same_v<T, LineSource>) {
            d = std::max(d, src.diameter);
          } else {
            d = std::max(d, src.diameter.d_max);
          }
        },
        s.how);
  return d;
}

std::vector<IdRange> seed_particles(ParticleStore& store, const std::vector<InitSource>& sources,
                                    const Domain& domain) {
  const std::size_t n_new = particle_count(sources, domain);
  double d_max = max_diameter(sources);
  for (double d : store.d) d_max = std::max(d_max, d);
  store.reserve(store.size() + n_new);
  Placer pl{store, OverlapGrid(domain, d_max, store.size() + n_new), domain, 0};
  for (std::size_t i = 0; i < store.size(); ++i) {
    pl.grid.insert(store, i);
    pl.next_id = std::max(pl.next_id, store.id[i] + 1);
  }
  std::vector<IdRange> ranges;
  ranges.reserve(sources.size());
  for (const InitSource& s : sources) {
    const std::uint64_t first = pl.next_id;
    std::visit([&](const auto& src) { place(pl, src, s.origin); }, s.how);
    ranges.emplace_back(first, pl.next_id);
  }
  return ranges;
}

std::vector<std::uint64_t> trajectory_ids(const TrajectoryParams& traj, const std::vector<IdRange>& ranges) {
  const auto range_of = [&](std::size_t source, const char* what) -> const IdRange& {
    if (source < 1 || source > ranges.size())
      throw std::invalid_argument(fmt::format("trajectories: {} {} is not a source (there are {} [[particles.init]])",
                                              what, source, ranges.size()));
    return ranges[source - 1];
  };
  std::vector<std::uint64_t> ids;
  for (std::size_t s : traj.sources) {
    const IdRange& r = range_of(s, "source");
    for (std::uint64_t id = r.first; id < r.second; ++id) ids.push_back(id);
  }
  if (traj.random_count > 0) {
    const IdRange& r = range_of(traj.random_source, "random source");
    const std::uint64_t n = r.second - r.first;
    if (traj.random_count > n)
      throw std::invalid_argument(fmt::format("trajectories: {} random particles requested from source {}, which has {}",
                                              traj.random_count, traj.random_source, n));
    // Selection sampling: id number t (0-based) of the n is taken with probability
    // (still needed) / (still left), which draws a uniformly random subset of exactly `count`.
    std::mt19937_64 gen(traj.random_seed);
    std::uint64_t needed = traj.random_count;
    for (std::uint64_t t = 0; t < n && needed > 0; ++t)
      if (static_cast<double>(n - t) * uniform01(gen()) < static_cast<double>(needed)) {
        ids.push_back(r.first + t);
        --needed;
      }
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

}  // namespace sluice::seeding
