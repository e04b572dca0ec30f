// CollisionRecorder: see collision_record.hpp.
#include "solver/particles/collision_record.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <stdexcept>

namespace sluice {

namespace {

using records::PairImpact;
using records::WallImpact;

// Bit patterns, so that the order is total even between values that compare equal (-0.0, 0.0):
// records equal under it are bitwise equal, and the sorted sequence is unique.
inline std::uint64_t bits(double v) noexcept { return std::bit_cast<std::uint64_t>(v); }

bool wall_before(const WallImpact& a, const WallImpact& b) noexcept {
  if (a.t != b.t) return a.t < b.t;
  if (a.id != b.id) return a.id < b.id;
  if (a.wall != b.wall) return a.wall < b.wall;
  const std::array<std::uint64_t, 8> ka{bits(a.t), bits(a.x.x), bits(a.x.y), bits(a.x.z),
                                        bits(a.v_n), bits(a.v_t), bits(a.angle), bits(a.mass)};
  const std::array<std::uint64_t, 8> kb{bits(b.t), bits(b.x.x), bits(b.x.y), bits(b.x.z),
                                        bits(b.v_n), bits(b.v_t), bits(b.angle), bits(b.mass)};
  return ka < kb;
}

bool pair_before(const PairImpact& a, const PairImpact& b) noexcept {
  if (a.t != b.t) return a.t < b.t;
  if (a.id_a != b.id_a) return a.id_a < b.id_a;
  if (a.id_b != b.id_b) return a.id_b < b.id_b;
  const std::array<std::uint64_t, 4> ka{bits(a.t), bits(a.v_n), bits(a.v_t), bits(a.angle)};
  const std::array<std::uint64_t, 4> kb{bits(b.t), bits(b.v_n), bits(b.v_t), bits(b.angle)};
  return ka < kb;
}

}  // namespace

CollisionRecorder::CollisionRecorder(double rho_p, std::size_t expected_ids) : rho_p_(rho_p), counts_(expected_ids, 0) {
  if (!(rho_p > 0.0)) throw std::invalid_argument("CollisionRecorder: the particle density must be > 0");
}

void CollisionRecorder::begin_drift(int threads) {
  const std::size_t n = static_cast<std::size_t>(std::max(threads, 1));
  if (stages_.size() < n) stages_.resize(n);
  for (Stage& s : stages_) {
    s.wall.clear();
    s.pair.clear();
  }
}

template <class T>
void CollisionRecorder::append(std::vector<T>& v, const T* first, const T* last) {
  const std::size_t n = v.size() + static_cast<std::size_t>(last - first);
  if (n > v.capacity()) v.reserve(std::max(n, 2 * v.capacity()));
  v.insert(v.end(), first, last);
}

void CollisionRecorder::stage_walls(int t, const records::WallImpact* first, const records::WallImpact* last) {
  append(stages_[static_cast<std::size_t>(t)].wall, first, last);
}

void CollisionRecorder::stage_pairs(int t, const records::PairImpact* first, const records::PairImpact* last) {
  append(stages_[static_cast<std::size_t>(t)].pair, first, last);
}

void CollisionRecorder::finish_drift() {
  const std::size_t w0 = wall_.size(), p0 = pair_.size();
  for (Stage& s : stages_) {
    append(wall_, s.wall.data(), s.wall.data() + s.wall.size());
    append(pair_, s.pair.data(), s.pair.data() + s.pair.size());
    s.wall.clear();
    s.pair.clear();
  }
  std::sort(wall_.begin() + static_cast<std::ptrdiff_t>(w0), wall_.end(), wall_before);
  std::sort(pair_.begin() + static_cast<std::ptrdiff_t>(p0), pair_.end(), pair_before);
  for (std::size_t k = p0; k < pair_.size(); ++k) {
    const std::uint64_t hi = pair_[k].id_b;  // id_a < id_b
    if (hi >= counts_.size()) counts_.resize(static_cast<std::size_t>(hi) + 1, 0);
    ++counts_[static_cast<std::size_t>(pair_[k].id_a)];
    ++counts_[static_cast<std::size_t>(hi)];
  }
}

void CollisionRecorder::clear() {
  for (Stage& s : stages_) {
    s.wall.clear();
    s.pair.clear();
  }
  wall_.clear();
  pair_.clear();
  std::fill(counts_.begin(), counts_.end(), 0);
  wall_first_ = pair_first_ = 0;
}

void CollisionRecorder::drop_records() {
  wall_first_ += wall_.size();
  pair_first_ += pair_.size();
  wall_.clear();
  pair_.clear();
}

}  // namespace sluice
