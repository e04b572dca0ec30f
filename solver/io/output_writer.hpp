// Output folder of a run: the per-snapshot HDF5 files snapshot_NNNNNN.h5 and their XDMF indices,
// particles.xmf (when the scene has particles) and fluid.xmf (when it has a solved fluid); layout
// in docs/output.md. Creating the writer creates the folder, so callers create it only after the
// case has been validated and the scene built.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "solver/io/hdf5_snapshot.hpp"
#include "solver/io/xdmf_index.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice {

struct StateArchive;

class OutputWriter {
 public:
  /// Creates `dir` (and its parents). `fluid`: the solver whose fields the snapshots will hold
  /// (its grid fixes fluid.xmf's layout), or nullptr. Throws OutputError.
  explicit OutputWriter(std::filesystem::path dir, const fluid::FluidSolver* fluid = nullptr);

  /// Writes snapshot number snapshots() (file snapshot_NNNNNN.h5) and rewrites the index of each
  /// phase it holds. `content.fluid` must be the solver given to the constructor (or null).
  void snapshot(const SnapshotContent& content, double time, std::uint64_t step);
  void snapshot(const ParticleStore& store, double time, std::uint64_t step) {
    snapshot(SnapshotContent{&store, nullptr}, time, step);
  }

  [[nodiscard]] const std::filesystem::path& dir() const noexcept { return dir_; }
  [[nodiscard]] std::size_t snapshots() const noexcept { return count_; }
  /// particles.xmf's content (entries only for snapshots that held particles).
  [[nodiscard]] const XdmfIndex& index() const noexcept { return index_; }
  /// fluid.xmf's content; absent without a fluid solver.
  [[nodiscard]] const std::optional<FluidXdmfIndex>& fluid_index() const noexcept { return fluid_index_; }
  /// The snapshot count and the indices' entries into / from a checkpoint (solver/checkpoint_state.cpp). load_state expects an object
  /// built from the same case; it throws CheckpointError on a missing or mis-sized entry.
  void save_state(StateArchive& a) const;
  void load_state(const StateArchive& a);

 private:
  std::filesystem::path dir_;
  std::size_t count_ = 0;
  XdmfIndex index_;
  std::optional<FluidXdmfIndex> fluid_index_;
  std::vector<double> scratch_;
};

}  // namespace sluice
