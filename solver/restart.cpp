// Restart: see restart.hpp.
#include "solver/restart.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>
#include <omp.h>

namespace sluice {

namespace {

const char* axis_name[3] = {"x", "y", "z"};

/// FNV-1a over 64-bit words (a fingerprint of arrays too long to list).
class Hash {
 public:
  void add(std::uint64_t w) noexcept {
    for (int b = 0; b < 8; ++b) {
      h_ ^= (w >> (8 * b)) & 0xffu;
      h_ *= 0x100000001b3ull;
    }
  }
  void add(double x) noexcept { add(std::bit_cast<std::uint64_t>(x)); }
  [[nodiscard]] std::string text() const { return fmt::format("{:016x}", h_); }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

const char* loop_kind(const Scene& sc) {
  if (sc.coupled()) return "particles with a solved fluid";
  if (sc.has_fluid_solver()) return "a solved fluid without particles";
  return "particles without a solved fluid";
}

/// Why a checkpoint whose averaging window was `old` ("[start, end] s", case_fingerprint) cannot
/// continue into a case whose window is `now` (empty: it can). The average so far, over
/// [start, min(t, end)], is the new window's so far when the start is the same and the checkpoint's
/// time t lies before both ends (a raised run.t_end moves the end of a window that leaves it out).
std::string average_window_change(const std::string& old, const std::string& now, double t, double dt) {
  double s0 = 0.0, e0 = 0.0, s1 = 0.0, e1 = 0.0;
  if (std::sscanf(old.c_str(), "[%lf, %lf] s", &s0, &e0) != 2 || std::sscanf(now.c_str(), "[%lf, %lf] s", &s1, &e1) != 2)
    return fmt::format("  fluid time average: {} in the checkpoint, {} in the case", old, now);
  if (s0 != s1)
    return fmt::format("  fluid.average.start: {} s in the checkpoint, {} s in the case (a restart may move the window's end, "
                       "never its start)",
                       s0, s1);
  // The tolerance of FieldAverage's window bounds: a millionth of a step.
  const double tol = 1e-6 * dt;
  if (t > e0 + tol || t > e1 + tol)
    return fmt::format("  fluid.average.end (run.t_end where left out): {} s in the checkpoint, {} s in the case (the "
                       "window's end may change on restart only while the checkpoint, at t = {} s, lies before both ends)",
                       e0, e1, t);
  return {};
}

}  // namespace

void save_particles(StateArchive& a, const ParticleStore& s) {
  // Names spelt out: the last good state is saved after every step, without allocating.
  static constexpr const char* position[3] = {"particles/position_x", "particles/position_y", "particles/position_z"};
  static constexpr const char* velocity[3] = {"particles/velocity_x", "particles/velocity_y", "particles/velocity_z"};
  static constexpr const char* omega[3] = {"particles/angular_velocity_x", "particles/angular_velocity_y",
                                           "particles/angular_velocity_z"};
  static constexpr const char* fluid[3] = {"particles/fluid_velocity_x", "particles/fluid_velocity_y",
                                           "particles/fluid_velocity_z"};
  a.put_u("particles/id", s.id);
  for (std::size_t k = 0; k < 3; ++k) {
    a.put(position[k], s.x[k]);
    a.put(velocity[k], s.u[k]);
    if (s.fields().omega) a.put(omega[k], s.omega[k]);
    if (s.fields().fluid_at_p) a.put(fluid[k], s.u_f[k]);
  }
  a.put("particles/diameter", s.d);
  if (s.fields().fluid_at_p) a.put("particles/alpha_f", s.alpha_f);
}

void load_particles(const StateArchive& a, ParticleStore& s) {
  const std::size_t n = a.counts("particles/id").size();
  s.resize(n);
  a.get("particles/id", s.id, n);
  for (int k = 0; k < 3; ++k) {
    a.get(fmt::format("particles/position_{}", axis_name[k]), s.x[k], n);
    a.get(fmt::format("particles/velocity_{}", axis_name[k]), s.u[k], n);
    if (s.fields().omega) a.get(fmt::format("particles/angular_velocity_{}", axis_name[k]), s.omega[k], n);
    if (s.fields().fluid_at_p) {
      // Out-of-plane components are empty until the first gather.
      const std::string name = fmt::format("particles/fluid_velocity_{}", axis_name[k]);
      a.get(name, s.u_f[k]);
      if (!s.u_f[k].empty() && s.u_f[k].size() != n) a.get(name, s.u_f[k], n);
    }
  }
  a.get("particles/diameter", s.d, n);
  if (s.fields().fluid_at_p) a.get("particles/alpha_f", s.alpha_f, n);
}

std::vector<std::pair<std::string, std::string>> case_fingerprint(const Scene& sc) {
  std::vector<std::pair<std::string, std::string>> f;
  f.emplace_back("time loop", loop_kind(sc));
  f.emplace_back("run.dt", fmt::format("{} s", sc.run.dt));
  const ParticleStore& p = sc.particles;
  f.emplace_back("particles", fmt::format("{}", p.size()));
  std::string fields = "position, velocity, diameter";
  if (p.fields().omega) fields += ", angular velocity";
  if (p.fields().fluid_at_p) fields += ", fluid at the particle";
  f.emplace_back("particle fields", fields);
  {
    std::vector<std::pair<std::uint64_t, double>> idd(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) idd[i] = {p.id[i], p.d[i]};
    std::sort(idd.begin(), idd.end());
    Hash h;
    for (const auto& [id, d] : idd) {
      h.add(id);
      h.add(d);
    }
    f.emplace_back("particle ids and diameters (hash)", h.text());
  }
  f.emplace_back("drag law", law_name(sc.drag));
  f.emplace_back("particle integrator", law_name(sc.integrator));
  f.emplace_back("buoyancy", sc.buoyancy ? "on" : "off");
  // Listed only when on, so that checkpoints written before these forces existed still match.
  if (sc.added_mass) f.emplace_back("added mass", fmt::format("on, C_A rho_f = {} kg/m^3", sc.kick.rho_added));
  if (!std::holds_alternative<lift::NoLift>(sc.lift)) f.emplace_back("lift law", law_name(sc.lift));
  f.emplace_back("collisions", sc.collisions ? "on" : "off");
  if (sc.collisions)
    f.emplace_back("enduring contacts", sc.collisions->params().contact_speed > 0.0 ? "on" : "off");
  if (sc.fluid_solver) {
    const fluid::FluidSolver& fs = *sc.fluid_solver;
    const fluid::Grid& g = fs.grid();
    f.emplace_back("fluid grid", fmt::format("{}D, {} x {} x {} cells", g.dim(), g.n(0), g.n(1), g.n(2)));
    Hash h;
    for (int d = 0; d < 3; ++d)
      for (int i = 0; i <= g.n(d); ++i) h.add(g.face(d, i));
    for (int c = 0; c < g.cells(); ++c) h.add(static_cast<std::uint64_t>(fs.topology().solid(c)));
    f.emplace_back("fluid grid faces and solid cells (hash)", h.text());
    const fluid::FluidParams& fp = fs.params();
    f.emplace_back("fluid algorithm", fp.algorithm == fluid::Algorithm::piso ? "piso" : "simplec");
    f.emplace_back("fluid time scheme", fp.steady ? "steady" : fp.time_scheme == fluid::TimeScheme::bdf2 ? "bdf2" : "euler");
    f.emplace_back("turbulence", fp.turbulence == fluid::TurbulenceModel::k_epsilon ? "k_epsilon" : "laminar");
    f.emplace_back("fluid time average",
                   sc.average ? fmt::format("[{}, {}] s", sc.average->start, sc.average->end) : std::string("off"));
  }
  if (sc.coupler) {
    const CouplingParams& cp = sc.coupler->params();
    f.emplace_back("coupling.mode", cp.mode == CouplingMode::one_way   ? "one_way"
                                    : cp.mode == CouplingMode::two_way ? "two_way"
                                                                       : "four_way");
    f.emplace_back("coupling.substeps", fmt::format("{}", cp.substeps));
    f.emplace_back("coupling.semi_implicit", cp.semi_implicit ? "true" : "false");
    f.emplace_back("coupling: implicit pressure drag", sc.coupler->pressure_drag() ? "on" : "off");
  }
  if (p.size() > 0) {
    f.emplace_back("run.collision_statistics", sc.collision_statistics ? "true" : "false");
    Hash h;
    for (const std::uint64_t id : sc.tracked_ids) h.add(id);
    f.emplace_back("tracked particles",
                   sc.tracked_ids.empty() ? std::string("none")
                                          : fmt::format("{} (hash {}), every {} steps", sc.tracked_ids.size(), h.text(),
                                                        sc.track_every));
  }
  return f;
}

void save_meta(StateArchive& a, const Scene& sc, std::uint64_t step, double t) {
  a.put_u("meta/step", step);
  a.put("meta/time", t);
  a.put_text("meta/case_name", sc.name);
  a.put_u("meta/threads", static_cast<std::uint64_t>(omp_get_max_threads()));
  // The fingerprint describes the case, which a run does not change (no particle is added or
  // removed, ids and diameters are fixed): an archive refilled every step computes it once.
  if (a.has("meta/fingerprint_items")) return;
  std::string what, value;
  for (const auto& [k, v] : case_fingerprint(sc)) {
    what.append(k).push_back('\n');
    value.append(v).push_back('\n');
  }
  a.put_text("meta/fingerprint_items", what);
  a.put_text("meta/fingerprint_values", value);
}

void check_restart(const StateArchive& a, const Scene& sc, const std::string& file, const std::string& case_file) {
  const auto lines = [](const std::string& s) {
    std::vector<std::string> v;
    std::size_t b = 0;
    for (std::size_t e; (e = s.find('\n', b)) != std::string::npos; b = e + 1) v.push_back(s.substr(b, e - b));
    return v;
  };
  std::vector<std::string> items, values;
  try {
    items = lines(a.string("meta/fingerprint_items"));
    values = lines(a.string("meta/fingerprint_values"));
    (void)a.count("meta/step");
    (void)a.scalar("meta/time");
  } catch (const CheckpointError& e) {
    throw CheckpointError(fmt::format("{}: error: not a complete checkpoint ({})", file, e.what()));
  }
  const double t = a.scalar("meta/time");
  std::vector<std::string> diffs;
  const auto now = case_fingerprint(sc);
  for (const auto& [k, v] : now) {
    const auto it = std::find(items.begin(), items.end(), k);
    if (it == items.end()) {
      diffs.push_back(fmt::format("  {}: absent from the checkpoint, {} in the case", k, v));
      continue;
    }
    const std::size_t i = static_cast<std::size_t>(it - items.begin());
    const std::string& old = i < values.size() ? values[i] : std::string();
    if (old == v) continue;
    if (k == "fluid time average" && old != "off" && v != "off") {
      if (std::string why = average_window_change(old, v, t, sc.run.dt); !why.empty()) diffs.push_back(why);
      continue;
    }
    diffs.push_back(fmt::format("  {}: {} in the checkpoint, {} in the case", k, old, v));
  }
  for (std::size_t i = 0; i < items.size(); ++i)
    if (std::none_of(now.begin(), now.end(), [&](const auto& kv) { return kv.first == items[i]; }))
      diffs.push_back(fmt::format("  {}: {} in the checkpoint, absent from the case", items[i],
                                  i < values.size() ? values[i] : std::string()));
  if (!diffs.empty()) {
    std::string msg = fmt::format("{}: error: the checkpoint was written by a case that differs from {}:", file, case_file);
    for (const std::string& d : diffs) msg.append("\n").append(d);
    throw CheckpointError(msg);
  }
  if (t > sc.run.t_end)
    throw CheckpointError(fmt::format("{}: error: the checkpoint is at t = {} s, past run.t_end = {} s of {}", file, t,
                                      sc.run.t_end, case_file));
  // A run whose t_end is no whole number of steps ends with a shorter step; continued past that
  // end, the next step would span more than dt, which the uninterrupted run never takes.
  const std::uint64_t step = a.count("meta/step");
  if (t < sc.run.t_end && std::abs(static_cast<double>(step) * sc.run.dt - t) > 1e-6 * sc.run.dt)
    throw CheckpointError(fmt::format("{}: error: the checkpoint is at t = {} s, after step {} that was shortened to the "
                                      "run.t_end of its run (not {} x dt = {} s): continued to run.t_end = {} s, its next step "
                                      "would be longer than dt",
                                      file, t, step, step, static_cast<double>(step) * sc.run.dt, sc.run.t_end));
}

}  // namespace sluice
