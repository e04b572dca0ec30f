// TrajectoryRecorder and the trajectories.h5 writer: see trajectory_recorder.hpp. The HDF5 helpers
// (RAII handles, attributes, datasets with units, the file frame) are those of hdf5_writer.hpp.
#include "solver/io/trajectory_recorder.hpp"

#include <algorithm>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "solver/io/hdf5_writer.hpp"

namespace sluice {

namespace {

constexpr std::size_t kAbsent = std::numeric_limits<std::size_t>::max();

}  // namespace

TrajectoryRecorder::TrajectoryRecorder(std::vector<std::uint64_t> ids)
    : ids_(std::move(ids)), index_(ids_.size(), kAbsent) {
  slot_.reserve(ids_.size());
  for (std::size_t k = 0; k < ids_.size(); ++k)
    if (!slot_.emplace(ids_[k], k).second)
      throw std::invalid_argument("TrajectoryRecorder: particle id " + std::to_string(ids_[k]) + " is listed twice");
}

void TrajectoryRecorder::set_groups(const ParticleOrigins& o) {
  source_.assign(ids_.size(), 0);
  listed_.assign(ids_.size(), 0);
  for (std::size_t k = 0; k < ids_.size(); ++k) {
    for (std::size_t s = 0; s < o.source_ids.size(); ++s)
      if (ids_[k] >= o.source_ids[s].first && ids_[k] < o.source_ids[s].second)
        source_[k] = static_cast<std::uint32_t>(s + 1);
    listed_[k] = std::find(o.trajectory_sources.begin(), o.trajectory_sources.end(), source_[k]) !=
                         o.trajectory_sources.end()
                     ? 1
                     : 0;
  }
}

void TrajectoryRecorder::reserve(std::size_t samples) {
  time_.reserve(samples);
  pos_.reserve(3 * samples * ids_.size());
  vel_.reserve(3 * samples * ids_.size());
}

void TrajectoryRecorder::relocate(const ParticleStore& s) {
  std::fill(index_.begin(), index_.end(), kAbsent);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (const auto it = slot_.find(s.id[i]); it != slot_.end()) index_[it->second] = i;
}

void TrajectoryRecorder::sample(double t, const ParticleStore& s) {
  // The cached indices hold while the store keeps its order; an absent id forces the check too,
  // since it may have been inserted meanwhile.
  bool valid = true;
  for (std::size_t k = 0; k < ids_.size() && valid; ++k)
    valid = index_[k] < s.size() && s.id[index_[k]] == ids_[k];
  if (!valid) relocate(s);
  time_.push_back(t);
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < ids_.size(); ++k) {
    const std::size_t i = index_[k];
    const Vec3d x = i == kAbsent ? Vec3d{nan, nan, nan} : s.position(i);
    const Vec3d u = i == kAbsent ? Vec3d{nan, nan, nan} : s.velocity(i);
    for (int a = 0; a < 3; ++a) {
      pos_.push_back(x[a]);
      vel_.push_back(u[a]);
    }
  }
}

void TrajectoryRecorder::write(const std::filesystem::path& file) const {
  h5::write_file(file, [&](hid_t f) {
    const std::int32_t version = trajectory_format_version;
    h5::scalar_attribute(f, "format_version", H5T_NATIVE_INT32, version);
    h5::string_attribute(f, "sluice_version", SLUICE_VERSION);
    const std::uint64_t m = time_.size(), k = ids_.size();
    h5::scalar_attribute(f, "samples", H5T_NATIVE_UINT64, m);
    h5::scalar_attribute(f, "particles", H5T_NATIVE_UINT64, k);
    h5::dataset(f, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m}, time_.data(), "s");
    h5::dataset(f, "id", H5T_STD_U64LE, H5T_NATIVE_UINT64, {k}, ids_.data(), "-");
    if (!source_.empty()) {
      h5::dataset(f, "source", H5T_STD_U32LE, H5T_NATIVE_UINT32, {k}, source_.data(), "-");
      h5::dataset(f, "listed", H5T_STD_U8LE, H5T_NATIVE_UINT8, {k}, listed_.data(), "-");
    }
    h5::dataset(f, "position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m, k, 3}, pos_.data(), "m");
    h5::dataset(f, "velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m, k, 3}, vel_.data(), "m/s");
  });
}

void TrajectoryRecorder::write_segment(const std::filesystem::path& file) const {
  h5::write_file(file, [&](hid_t f) {
    const std::int32_t version = record_segment_format_version;
    h5::scalar_attribute(f, "format_version", H5T_NATIVE_INT32, version);
    h5::string_attribute(f, "sluice_version", SLUICE_VERSION);
    const std::uint64_t m = time_.size(), k = ids_.size();
    h5::scalar_attribute(f, "samples", H5T_NATIVE_UINT64, m);
    h5::scalar_attribute(f, segment_first_attribute, H5T_NATIVE_UINT64, first_);
    h5::scalar_attribute(f, "particles", H5T_NATIVE_UINT64, k);
    h5::dataset(f, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m}, time_.data(), "s");
    h5::dataset(f, "id", H5T_STD_U64LE, H5T_NATIVE_UINT64, {k}, ids_.data(), "-");
    h5::dataset(f, "position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m, k, 3}, pos_.data(), "m");
    h5::dataset(f, "velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m, k, 3}, vel_.data(), "m/s");
  });
}

void TrajectoryRecorder::drop_samples() {
  first_ += time_.size();
  time_.clear();
  pos_.clear();
  vel_.clear();
}

std::vector<RecordTable> trajectory_tables() { return {RecordTable{"/", "samples", {"time", "position", "velocity"}}}; }

RecordStore trajectory_store(const std::filesystem::path& dir, const TrajectoryRecorder& rec) {
  return RecordStore(dir / "trajectories.h5", trajectory_tables(), [&rec](hid_t f) {
    h5::scalar_attribute(f, "format_version", H5T_NATIVE_INT32, static_cast<std::int32_t>(record_segment_format_version));
    h5::string_attribute(f, "sluice_version", SLUICE_VERSION);
    const std::uint64_t k = rec.ids().size();
    h5::scalar_attribute(f, "particles", H5T_NATIVE_UINT64, k);
    h5::dataset(f, "id", H5T_STD_U64LE, H5T_NATIVE_UINT64, {k}, rec.ids().data(), "-");
  });
}

void merge_trajectories(const RecordStore& store, const TrajectoryRecorder& rec) {
  store.merge([&rec](hid_t f) {
    const std::int32_t version = trajectory_format_version;
    h5::scalar_attribute(f, "format_version", H5T_NATIVE_INT32, version);
    h5::string_attribute(f, "sluice_version", SLUICE_VERSION);
    const std::uint64_t k = rec.ids().size();
    h5::scalar_attribute(f, "particles", H5T_NATIVE_UINT64, k);
    h5::dataset(f, "id", H5T_STD_U64LE, H5T_NATIVE_UINT64, {k}, rec.ids().data(), "-");
    if (!rec.sources().empty()) {
      h5::dataset(f, "source", H5T_STD_U32LE, H5T_NATIVE_UINT32, {k}, rec.sources().data(), "-");
      h5::dataset(f, "listed", H5T_STD_U8LE, H5T_NATIVE_UINT8, {k}, rec.listed().data(), "-");
    }
  });
}

}  // namespace sluice
