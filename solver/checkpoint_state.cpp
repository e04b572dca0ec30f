// The save_state / load_state members of the classes whose state a checkpoint holds (each
// declared in its own header), gathered here so that the checkpoint's names are in one place.
// Each class writes the arrays the next step reads and that are not recomputed from the others
// before they are read; work arrays rebuilt at the start of a step are left out.
#include <algorithm>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/coupling/coupler.hpp"
#include "solver/fluid/field_average.hpp"
#include "solver/fluid/fluid_solver.hpp"
#include "solver/fluid/k_epsilon.hpp"
#include "solver/io/output_writer.hpp"
#include "solver/io/state_archive.hpp"
#include "solver/io/trajectory_recorder.hpp"
#include "solver/particles/collision_engine.hpp"
#include "solver/particles/collision_record.hpp"

namespace sluice {

namespace {

/// `base` followed by the digit `d` (0 to 9), held without a heap allocation: the names of
/// per-component entries, which save_state writes after every step.
class IndexedName {
 public:
  IndexedName(std::string_view base, std::size_t d) noexcept : n_(std::min(base.size(), sizeof buf_ - 1)) {
    std::copy_n(base.data(), n_, buf_);
    buf_[n_++] = static_cast<char>('0' + d % 10);
  }
  operator std::string_view() const noexcept { return {buf_, n_}; }   // implicit: passed as a name

 private:
  char buf_[64];
  std::size_t n_;
};

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

}  // namespace

// --- CollisionEngine: the TC clocks (by store index), the warm start of the enduring contacts
// (by particle ids) and the learnt boost of K. The Verlet list is rebuilt by the first drift
// after a load (the results do not depend on the list, collision_engine.hpp).
void CollisionEngine::save_state(StateArchive& a) const {
  a.put("engine/t_last", t_last_);
  a.put("engine/boost", boost_);
  // Filled in place: the archive's arrays keep their capacity from one step to the next.
  std::vector<std::uint64_t>& ka = a.u64_slot("engine/warm_a");
  std::vector<std::uint64_t>& kb = a.u64_slot("engine/warm_b");
  std::vector<double>& acc = a.f64_slot("engine/warm_impulse");
  ka.clear();
  kb.clear();
  acc.clear();
  // Scratch kept between calls: the last good state is saved after every step.
  static thread_local std::vector<WarmStart> warm;
  candidate_impulses(warm);
  for (const WarmStart& w : warm) {
    ka.push_back(w.a);
    kb.push_back(w.b);
    acc.insert(acc.end(), {w.acc.n, w.acc.t.x, w.acc.t.y, w.acc.t.z});
  }
}

void CollisionEngine::load_state(const StateArchive& a) {
  a.get("engine/t_last", t_last_);
  boost_ = a.scalar("engine/boost");
  const std::vector<std::uint64_t>& ka = a.counts("engine/warm_a");
  const std::vector<std::uint64_t>& kb = a.counts("engine/warm_b", ka.size());
  const std::vector<double>& acc = a.doubles("engine/warm_impulse", 4 * ka.size());
  warm_.clear();
  for (std::size_t k = 0; k < ka.size(); ++k)
    warm_.push_back(WarmStart{ka[k], kb[k], collision::ContactImpulse{acc[4 * k], {acc[4 * k + 1], acc[4 * k + 2], acc[4 * k + 3]}}});
  // The next contact solve builds its candidates anew and takes their impulses from warm_.
  cand_.clear();
  cand_acc_.clear();
  cand_ids_.clear();
  list_ok_ = false;
}

// --- CollisionRecorder: the records not yet in a record segment (those before are counted by
// their offsets) and the per-id counts.
void CollisionRecorder::save_state(StateArchive& a, std::size_t walls, std::size_t pairs) const {
  if (walls < wall_first_ || pairs < pair_first_)
    throw std::logic_error("CollisionRecorder::save_state: records before the ones held were asked for");
  walls = static_cast<std::size_t>(std::min<std::uint64_t>(walls - wall_first_, wall_.size()));
  pairs = static_cast<std::size_t>(std::min<std::uint64_t>(pairs - pair_first_, pair_.size()));
  a.put_u("collisions/wall_first", wall_first_);
  a.put_u("collisions/pair_first", pair_first_);
  std::vector<double> wf;
  std::vector<std::uint64_t> wid, wside;
  for (std::size_t k = 0; k < walls; ++k) {
    const records::WallImpact& w = wall_[k];
    wf.insert(wf.end(), {w.t, w.x.x, w.x.y, w.x.z, w.v_n, w.v_t, w.angle, w.mass});
    wid.push_back(w.id);
    wside.push_back(static_cast<std::uint64_t>(w.wall));
  }
  a.put("collisions/wall_values", wf);
  a.put_u("collisions/wall_id", wid);
  a.put_u("collisions/wall_side", wside);
  std::vector<double> pf;
  std::vector<std::uint64_t> pa, pb;
  for (std::size_t k = 0; k < pairs; ++k) {
    const records::PairImpact& p = pair_[k];
    pf.insert(pf.end(), {p.t, p.v_n, p.v_t, p.angle});
    pa.push_back(p.id_a);
    pb.push_back(p.id_b);
  }
  a.put("collisions/pair_values", pf);
  a.put_u("collisions/pair_id_a", pa);
  a.put_u("collisions/pair_id_b", pb);
  std::vector<std::uint64_t> counts = counts_;   // less the pairs left out
  for (std::size_t k = pairs; k < pair_.size(); ++k) {
    --counts[static_cast<std::size_t>(pair_[k].id_a)];
    --counts[static_cast<std::size_t>(pair_[k].id_b)];
  }
  a.put_u("collisions/pair_counts", counts);
}

void CollisionRecorder::load_state(const StateArchive& a) {
  wall_first_ = a.count("collisions/wall_first");
  pair_first_ = a.count("collisions/pair_first");
  const std::vector<std::uint64_t>& wid = a.counts("collisions/wall_id");
  const std::vector<std::uint64_t>& wside = a.counts("collisions/wall_side", wid.size());
  const std::vector<double>& wf = a.doubles("collisions/wall_values", 8 * wid.size());
  wall_.clear();
  for (std::size_t k = 0; k < wid.size(); ++k) {
    const double* v = &wf[8 * k];
    wall_.push_back(records::WallImpact{v[0], {v[1], v[2], v[3]}, v[4], v[5], v[6], wid[k], v[7],
                                        static_cast<std::int32_t>(wside[k])});
  }
  const std::vector<std::uint64_t>& pa = a.counts("collisions/pair_id_a");
  const std::vector<std::uint64_t>& pb = a.counts("collisions/pair_id_b", pa.size());
  const std::vector<double>& pf = a.doubles("collisions/pair_values", 4 * pa.size());
  pair_.clear();
  for (std::size_t k = 0; k < pa.size(); ++k)
    pair_.push_back(records::PairImpact{pf[4 * k], pa[k], pb[k], pf[4 * k + 1], pf[4 * k + 2], pf[4 * k + 3]});
  a.get("collisions/pair_counts", counts_);
}

// --- TrajectoryRecorder: the samples not yet in a record segment (those before are counted by
// their offset; the store-index cache is rebuilt by the next sample).
void TrajectoryRecorder::save_state(StateArchive& a, std::size_t samples) const {
  if (samples < first_) throw std::logic_error("TrajectoryRecorder::save_state: samples before the ones held were asked for");
  samples = static_cast<std::size_t>(std::min<std::uint64_t>(samples - first_, time_.size()));
  const auto values = static_cast<std::ptrdiff_t>(3 * samples * ids_.size());
  a.put_u("trajectories/id", ids_);
  a.put_u("trajectories/first", first_);
  a.f64["trajectories/time"].assign(time_.begin(), time_.begin() + static_cast<std::ptrdiff_t>(samples));
  a.f64["trajectories/position"].assign(pos_.begin(), pos_.begin() + values);
  a.f64["trajectories/velocity"].assign(vel_.begin(), vel_.begin() + values);
}

void TrajectoryRecorder::load_state(const StateArchive& a) {
  first_ = a.count("trajectories/first");
  a.get("trajectories/time", time_);
  const std::size_t n = 3 * time_.size() * ids_.size();
  a.get("trajectories/position", pos_, n);
  a.get("trajectories/velocity", vel_, n);
}

}  // namespace sluice

namespace sluice::fluid {

// --- FluidSolver: the fields of t^n and t^{n-1} (and the iterate, which the next step starts
// from), the sources, the drive force, the step count (BDF2 after the first step), the phase
// times and the turbulence.
void FluidSolver::save_state(StateArchive& a) const {
  const FluidFields& f = fields_;
  for (int d = 0; d < grid_.dim(); ++d) {
    const auto k = static_cast<std::size_t>(d);
    a.put(IndexedName("fluid/u_", k), f.u[k]);
    a.put(IndexedName("fluid/u_old_", k), f.u_old[k]);
    a.put(IndexedName("fluid/u_old2_", k), f.u_old2[k]);
    a.put(IndexedName("fluid/source_", k), f.source[k]);
  }
  a.put("fluid/p", f.p);
  a.put("fluid/flux", f.flux);
  a.put("fluid/flux_old", f.flux_old);
  a.put("fluid/alpha", f.alpha);
  a.put("fluid/alpha_old", f.alpha_old);
  a.put("fluid/alpha_old2", f.alpha_old2);
  a.put("fluid/alpha_raw", f.alpha_raw);
  a.put("fluid/alpha_raw_old", f.alpha_raw_old);
  a.put("fluid/alpha_raw_old2", f.alpha_raw_old2);
  a.put("fluid/source_implicit", f.source_implicit);
  a.put("fluid/drive_force", {drive_.x, drive_.y, drive_.z});
  a.put("fluid/time", time_);
  a.put_u("fluid/steps", static_cast<std::uint64_t>(steps_));
  a.put("fluid/phase_times", {times_.assembly, times_.momentum_solve, times_.pressure_factor, times_.pressure_solve,
                              times_.correction, times_.turbulence});
  a.put_u("fluid/pressure_operator_setups", static_cast<std::uint64_t>(operator_setups_));
  // A kept pressure-correction operator is state: the next step may use it instead of its own.
  if (pc_.set && params_.pressure_matrix_tolerance > 0.0) {
    for (int d = 0; d < grid_.dim(); ++d)
      a.put(IndexedName("fluid/pressure_operator/d_c_", static_cast<std::size_t>(d)), pc_.d_c[static_cast<std::size_t>(d)]);
    a.put("fluid/pressure_operator/coef", pc_.coef);
  }
  if (const auto* ke = std::get_if<KEpsilon>(&turb_)) ke->save_state(a);
}

void FluidSolver::load_state(const StateArchive& a) {
  FluidFields& f = fields_;
  const auto n = static_cast<std::size_t>(grid_.cells());
  const auto nf = static_cast<std::size_t>(grid_.total_faces());
  for (int d = 0; d < grid_.dim(); ++d) {
    const std::string k = std::to_string(d);
    a.get("fluid/u_" + k, f.u[d], n);
    a.get("fluid/u_old_" + k, f.u_old[d], n);
    a.get("fluid/u_old2_" + k, f.u_old2[d], n);
    a.get("fluid/source_" + k, f.source[d], n);
  }
  a.get("fluid/p", f.p, n);
  a.get("fluid/flux", f.flux, nf);
  a.get("fluid/flux_old", f.flux_old, nf);
  a.get("fluid/alpha", f.alpha, n);
  a.get("fluid/alpha_old", f.alpha_old, n);
  a.get("fluid/alpha_old2", f.alpha_old2, n);
  a.get("fluid/alpha_raw", f.alpha_raw);
  const std::size_t nr = f.alpha_raw.size();
  if (nr != 0 && nr != n) throw CheckpointError("fluid/alpha_raw: " + std::to_string(nr) + " values, expected " + std::to_string(n));
  a.get("fluid/alpha_raw_old", f.alpha_raw_old, nr);
  a.get("fluid/alpha_raw_old2", f.alpha_raw_old2, nr);
  a.get("fluid/source_implicit", f.source_implicit, n);
  const std::vector<double>& dr = a.doubles("fluid/drive_force", 3);
  drive_ = {dr[0], dr[1], dr[2]};
  time_ = a.scalar("fluid/time");
  steps_ = static_cast<long>(a.count("fluid/steps"));
  const std::vector<double>& pt = a.doubles("fluid/phase_times", 6);
  times_ = PhaseTimes{pt[0], pt[1], pt[2], pt[3], pt[4], pt[5]};
  operator_setups_ =
      a.has("fluid/pressure_operator_setups") ? static_cast<long>(a.count("fluid/pressure_operator_setups")) : 0;
  pc_.set = a.has("fluid/pressure_operator/coef");
  pc_.alpha_valid = false;   // alpha at the set-up is not in the checkpoint: the exact check decides
  if (pc_.set) {
    for (int d = 0; d < grid_.dim(); ++d) a.get("fluid/pressure_operator/d_c_" + std::to_string(d), pc_.d_c[d], n);
    a.get("fluid/pressure_operator/coef", pc_.coef, n * static_cast<std::size_t>(topo_.slots()));
    // The same matrix factorises to the same factors: the continued run solves as the first did.
    fill_pressure_matrix(topo_, pc_, p_matrix_);
    p_solver_.compute(p_matrix_.matrix());
  }
  if (auto* ke = std::get_if<KEpsilon>(&turb_)) ke->load_state(a);
}

void KEpsilon::save_state(StateArchive& a) const {
  a.put("turbulence/k", k_);
  a.put("turbulence/epsilon", eps_);
  a.put("turbulence/k_old", k_old_);
  a.put("turbulence/epsilon_old", eps_old_);
  a.put("turbulence/mu_t", mu_t_);
  a.put("turbulence/production", production_);
  a.put("turbulence/wall_epsilon", wall_eps_);
}

void KEpsilon::load_state(const StateArchive& a) {
  const std::size_t n = k_.size();
  a.get("turbulence/k", k_, n);
  a.get("turbulence/epsilon", eps_, n);
  a.get("turbulence/k_old", k_old_, n);
  a.get("turbulence/epsilon_old", eps_old_, n);
  a.get("turbulence/mu_t", mu_t_, n);
  a.get("turbulence/production", production_, n);
  a.get("turbulence/wall_epsilon", wall_eps_, n);
}

}  // namespace sluice::fluid

namespace sluice::coupling {

// --- Coupler: the drag of the last fluid step and the drag share (pressure_drag). The weights
// and the pressure-gradient acceleration are recomputed by the gather that follows a load.
void Coupler::save_state(StateArchive& a) const {
  for (std::size_t d = 0; d < 3; ++d) a.put(IndexedName("coupling/previous_drag_", d), drag_prev_[d]);
  a.put("coupling/drag_share", share_);
}

void Coupler::load_state(const StateArchive& a) {
  for (int d = 0; d < 3; ++d) a.get("coupling/previous_drag_" + std::to_string(d), drag_prev_[d]);
  a.get("coupling/drag_share", share_);
  grad_p_ = nullptr;
  derived_current_ = false;
  weights_current_ = false;
}

}  // namespace sluice::coupling

namespace sluice::fluid {

// --- FieldAverage: the time integrals, the previous level and where the average stands.
void FieldAverage::save_state(StateArchive& a) const {
  for (std::size_t k = 0; k < slots_; ++k) {
    a.put(IndexedName("average/sum_", k), sum_[k]);
    a.put(IndexedName("average/last_", k), last_[k]);
  }
  a.put_u("average/next", next_);
  a.put_u("average/have_last", have_last_ ? 1u : 0u);
  a.put("average/weight", weight_);
  a.put("average/span", {from_, to_});
}

void FieldAverage::load_state(const StateArchive& a, const FluidSolver& fs) {
  for (std::size_t k = 0; k < slots_; ++k) {
    a.get("average/sum_" + std::to_string(k), sum_[k], sum_[k].size());
    a.get("average/last_" + std::to_string(k), last_[k], last_[k].size());
  }
  next_ = a.count("average/next");
  have_last_ = a.count("average/have_last") != 0;
  weight_ = a.scalar("average/weight");
  const std::vector<double>& span = a.doubles("average/span", 2);
  from_ = span[0];
  to_ = span[1];
  if (next_ == 0) return;
  // The window's end may have moved (check_restart accepts that only when the checkpoint lies
  // inside both windows): whether the checkpoint's level is kept follows this window, as in
  // sample(). A checkpoint at the old window's end did not keep it; it is the loaded fluid's.
  const double t1 = level_time(next_ - 1), t2 = level_time(next_);
  const bool keep = t1 < window_.end && t2 > window_.start && t2 > t1;
  if (keep && !have_last_) {
    const auto src = sources(fs);
    for (std::size_t k = 0; k < slots_; ++k) std::copy(src[k]->begin(), src[k]->end(), last_[k].begin());
  }
  have_last_ = keep;
}

}  // namespace sluice::fluid

namespace sluice {

// --- OutputWriter: the snapshot count and the XDMF indices' entries (the files they name are
// the run's earlier snapshots).
void OutputWriter::save_state(StateArchive& a) const {
  // Filled in place (after every step): the arrays and texts keep their capacity, and grow only
  // when a snapshot adds an entry.
  a.put_u("output/snapshots", count_);
  std::vector<double>& t = a.f64_slot("output/particle_index_time");
  std::vector<std::uint64_t>& count = a.u64_slot("output/particle_index_count");
  std::vector<std::uint64_t>& omega = a.u64_slot("output/particle_index_omega");
  std::string& files = a.text_slot("output/particle_index_files");
  t.clear();
  count.clear();
  omega.clear();
  files.clear();
  for (const XdmfIndex::Entry& e : index_.entries()) {
    t.push_back(e.time);
    count.push_back(e.count);
    omega.push_back(e.has_omega ? 1u : 0u);
    files.append(e.h5_file).push_back('\n');
  }
  std::vector<double>& ft = a.f64_slot("output/fluid_index_time");
  std::vector<std::uint64_t>& avg = a.u64_slot("output/fluid_index_average");
  std::string& ffiles = a.text_slot("output/fluid_index_files");
  ft.clear();
  avg.clear();
  ffiles.clear();
  if (fluid_index_)
    for (const FluidXdmfIndex::Entry& e : fluid_index_->entries()) {
      ft.push_back(e.time);
      avg.push_back(e.average ? 1u : 0u);
      ffiles.append(e.h5_file).push_back('\n');
    }
}

void OutputWriter::load_state(const StateArchive& a) {
  count_ = static_cast<std::size_t>(a.count("output/snapshots"));
  const std::vector<double>& t = a.doubles("output/particle_index_time");
  const std::vector<std::uint64_t>& count = a.counts("output/particle_index_count", t.size());
  const std::vector<std::uint64_t>& omega = a.counts("output/particle_index_omega", t.size());
  const std::vector<std::string> files = split_lines(a.string("output/particle_index_files"));
  if (files.size() != t.size()) throw CheckpointError("output/particle_index_files: one file name per entry expected");
  index_ = XdmfIndex{};
  for (std::size_t k = 0; k < t.size(); ++k)
    index_.add(XdmfIndex::Entry{t[k], files[k], static_cast<std::size_t>(count[k]), omega[k] != 0});
  const std::vector<double>& ft = a.doubles("output/fluid_index_time");
  const std::vector<std::uint64_t>& avg = a.counts("output/fluid_index_average", ft.size());
  const std::vector<std::string> ffiles = split_lines(a.string("output/fluid_index_files"));
  if (ffiles.size() != ft.size()) throw CheckpointError("output/fluid_index_files: one file name per entry expected");
  if (!fluid_index_ && !ft.empty()) throw CheckpointError("output/fluid_index_time: fluid entries for a scene without a fluid");
  if (fluid_index_) {
    const FluidXdmfIndex::Layout layout = fluid_index_->layout();
    fluid_index_.emplace(layout);
    for (std::size_t k = 0; k < ft.size(); ++k) fluid_index_->add(FluidXdmfIndex::Entry{ft[k], ffiles[k], avg[k] != 0});
  }
}

}  // namespace sluice
