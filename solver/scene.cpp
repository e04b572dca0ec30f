// Scene construction: see scene.hpp.
#include "solver/scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "kernels/fluid/inlet_profile.hpp"
#include "solver/particles/seeding.hpp"

namespace sluice {

namespace {

/// Per-particle bytes the collision engine keeps (bodies and their saved copies, counters, clocks,
/// cell list, candidate lists, cluster arrays): an estimate from its member list, for `check`.
constexpr std::size_t engine_bytes_per_particle = 400;

std::string human_bytes(std::size_t b) {
  if (b >= (std::size_t{1} << 30)) return fmt::format("{:.2f} GiB", static_cast<double>(b) / (1 << 30));
  if (b >= (std::size_t{1} << 20)) return fmt::format("{:.2f} MiB", static_cast<double>(b) / (1 << 20));
  return fmt::format("{:.1f} KiB", static_cast<double>(b) / 1024.0);
}

const char* name_of(fluid::ConvectionScheme s) {
  switch (s) {
    case fluid::ConvectionScheme::upwind: return "upwind";
    case fluid::ConvectionScheme::central: return "central";
    case fluid::ConvectionScheme::quick: return "QUICK (deferred correction)";
  }
  return "?";
}

const char* name_of(fluid::TurbulenceConvection s) {
  switch (s) {
    case fluid::TurbulenceConvection::upwind: return "upwind";
    case fluid::TurbulenceConvection::van_leer: return "Van Leer TVD (deferred correction)";
  }
  return "?";
}

const char* name_of(fluid::BoundaryKind k) {
  switch (k) {
    case fluid::BoundaryKind::wall: return "wall";
    case fluid::BoundaryKind::inlet: return "inlet";
    case fluid::BoundaryKind::outflow: return "outflow";
    case fluid::BoundaryKind::symmetry: return "symmetry";
    case fluid::BoundaryKind::periodic: return "periodic";
    case fluid::BoundaryKind::pressure_outlet: return "pressure outlet";
  }
  return "?";
}

const char* name_of(fluid::InletProfile p) {
  switch (p) {
    case fluid::InletProfile::uniform: return "uniform";
    case fluid::InletProfile::parabolic: return "parabolic";
    case fluid::InletProfile::power_law: return "power law";
    case fluid::InletProfile::table: return "table";
  }
  return "?";
}

std::string describe_linear_solver(const fluid::LinearSolverParams& p, fluid::GridShape shape, int solves = 2) {
  const fluid::Method m = fluid::resolve_method(p.method, shape, solves);
  const char* chosen = p.method == fluid::Method::automatic ? " (auto)" : "";
  if (m == fluid::Method::ldlt) return fmt::format("sparse direct LDL^T (CHOLMOD){}", chosen);
  const char* method = m == fluid::Method::cg ? "CG" : "BiCGSTAB";
  std::string pre = p.precond == fluid::Preconditioner::jacobi ? "Jacobi"
                    : p.precond == fluid::Preconditioner::ilu
                        ? (p.method == fluid::Method::cg ? "incomplete Cholesky" : "ILUT")
                        : fmt::format("multigrid {}-cycle", p.multigrid.cycle == fluid::Cycle::v ? "V" : "W");
  return fmt::format("{} + {}, tol {}, max {} iterations{}", method, pre, p.tol, p.max_iter, chosen);
}

/// Fluid solver memory per cell [bytes], an estimate from the member lists of FluidFields,
/// FluidSolver, MomentumSystem, PressureCorrectionSystem, Topology, the two stencil matrices, the
/// linear solvers' copies and work vectors and (k-epsilon) the turbulence fields and their solver.
/// Within about a third of the truth; it is what `sluice check` prints, not an accounting.
std::size_t fluid_bytes_per_cell(const fluid::FluidParams& p) {
  const double dim = p.dim;
  const double faces = p.dim == 2 ? 4.0 : 3.0;        // face slots per cell (a 2D grid has z faces too)
  const double nnz = 2.0 * dim + 1.0;                 // stencil entries per row
  const double matrix = 1.5 * nnz;                    // 8-byte value + 4-byte index, in doubles
  const fluid::GridShape shape{p.axes[0].n, p.axes[1].n, p.dim == 3 ? p.axes[2].n : 1};
  const auto solver_doubles = [&](const fluid::LinearSolverParams& l) {
    // LDL^T: a column-major copy and the factor, whose fill with the minimum-degree ordering grows
    // slowly with the grid (about 15 entries per row on the seed's 200 x 30 grid, 25 at 450^2).
    if (fluid::resolve_method(l.method, shape, p.correctors) == fluid::Method::ldlt)
      return matrix + 1.5 * (p.dim == 2 ? 25.0 : 60.0);
    const double work = l.method == fluid::Method::cg ? 4.0 : 8.0;
    const double mg_levels = p.dim == 2 ? 4.0 / 3.0 : 8.0 / 7.0;   // geometric sum of the hierarchy
    const double pre = l.precond == fluid::Preconditioner::jacobi ? 1.0
                       : l.precond == fluid::Preconditioner::ilu  ? 2.0 * matrix
                                                                  : mg_levels * (matrix + 3.0);
    return matrix + work + pre;   // the solver's copy of the matrix, its work vectors, the preconditioner
  };
  double d = 4.0 * dim + 5.0 + 3.0 * faces;           // fields: u (3 levels), source, p, alpha (3), flux (3)
  d += dim + dim * dim + 3.0 * dim + 3.0;             // gradients, outer iterate, PISO buffers, imbalance, Eigen vectors
  d += 2.0 * dim + 1.0;                               // per-cell grid coordinates, volume, face areas
  d += 4.0 * dim + 1.0 + 4.0;                         // momentum coefficients, pressure-correction system
  d += 2.0 * matrix;                                  // momentum and pressure stencil matrices
  d += solver_doubles(p.momentum_solver) + solver_doubles(p.pressure_solver);
  d += 2.0 * dim + 0.5 * faces;                       // topology: neighbours and faces (int), face map
  if (p.turbulence == fluid::TurbulenceModel::k_epsilon)
    d += 10.0 + matrix + solver_doubles(p.turbulence_solver);
  return static_cast<std::size_t>(8.0 * d);
}

std::string describe_fluid_solver(const fluid::FluidSolver& fs, double steady_tol) {
  const fluid::FluidParams& p = fs.params();
  const fluid::Grid& g = fs.grid();
  std::string s;
  std::string cells = fmt::format("{} x {}", g.n(0), g.n(1));
  if (p.dim == 3) cells += fmt::format(" x {}", g.n(2));
  std::string spacing;
  for (int d = 0; d < p.dim; ++d) {
    const fluid::AxisParams& a = p.axes[static_cast<std::size_t>(d)];
    if (a.growth != 1.0)
      spacing += fmt::format("{}{} stretched (growth {}{})", spacing.empty() ? "" : ", ", "xyz"[d], a.growth,
                             a.two_sided ? ", both ends" : "");
  }
  s += fmt::format("fluid       solved, {}D, {} = {} cells ({} fluid, {} solid), {}{}\n", p.dim, cells, g.cells(),
                   fs.topology().fluid_cells(), g.cells() - fs.topology().fluid_cells(),
                   spacing.empty() ? "uniform grid" : spacing, p.dim == 2 ? fmt::format(", depth {} m", p.depth) : "");
  s += fmt::format("            rho_f = {} kg/m^3, mu_f = {} Pa s, gravity [{}, {}, {}] m/s^2\n", p.rho, p.mu,
                   p.gravity.x, p.gravity.y, p.gravity.z);
  std::string sides;
  for (int side = 0; side < 2 * p.dim; ++side) {
    const fluid::BoundaryParams& b = p.boundary[static_cast<std::size_t>(side)];
    static constexpr const char* names[6] = {"x_lo", "x_hi", "y_lo", "y_hi", "z_lo", "z_hi"};
    std::string what = name_of(b.kind);
    if (b.kind == fluid::BoundaryKind::wall && (b.wall_velocity.x != 0 || b.wall_velocity.y != 0 || b.wall_velocity.z != 0))
      what += fmt::format(" moving [{}, {}, {}] m/s", b.wall_velocity.x, b.wall_velocity.y, b.wall_velocity.z);
    if (b.kind == fluid::BoundaryKind::inlet)
      what += fmt::format(" {} u_ref {} m/s", name_of(b.inlet.profile), b.inlet.u_ref);
    if (b.kind == fluid::BoundaryKind::inlet && p.turbulence == fluid::TurbulenceModel::k_epsilon)
      what += b.inlet.k_from == fluid::InletKFrom::mean ? " (k from the mean speed)" : " (k from the local speed)";
    sides += fmt::format("{}{} {}", sides.empty() ? "" : ", ", names[side], what);
  }
  s += fmt::format("            boundaries {}\n", sides);
  if (!p.solids.empty()) s += fmt::format("            {} solid box(es)\n", p.solids.size());
  if (p.drive_force.x != 0 || p.drive_force.y != 0 || p.drive_force.z != 0)
    s += fmt::format("            drive force [{}, {}, {}] N/m^3\n", p.drive_force.x, p.drive_force.y, p.drive_force.z);
  for (int d = 0; d < 3; ++d)
    if (std::isfinite(p.bulk_velocity[d])) s += fmt::format("            bulk velocity {} held at {} m/s\n", "xyz"[d], p.bulk_velocity[d]);
  if (p.steady)
    s += fmt::format("            steady: pseudo-time march, pseudo step dt, until the residuals < {}\n", steady_tol);
  else
    s += fmt::format("            transient: {}\n", p.time_scheme == fluid::TimeScheme::bdf2 ? "BDF2" : "implicit Euler");
  if (p.algorithm == fluid::Algorithm::piso)
    s += fmt::format("            PISO (collocated, Rhie-Chow), {}, {} pressure corrector(s), no under-relaxation\n",
                     p.max_outer == 1 ? std::string("one momentum predictor per step")
                                      : fmt::format("up to {} outer iterations per step, tol {}", p.max_outer, p.outer_tol),
                     p.correctors);
  else
    s += fmt::format("            SIMPLEC (collocated, Rhie-Chow), up to {} outer iteration(s) per step, tol {}, relax u {} p {}"
                     "{}\n",
                     p.max_outer, p.outer_tol, p.relax_u, p.relax_p,
                     p.correctors > 1 ? fmt::format(", {} pressure correctors", p.correctors) : std::string());
  s += fmt::format("            convection {}, diffusion central\n", name_of(p.convection));
  s += p.turbulence == fluid::TurbulenceModel::k_epsilon
           ? fmt::format("turbulence  k-epsilon (standard, log-law wall functions), convection {}, {}\n",
                         name_of(p.turbulence_convection),
                         p.algorithm == fluid::Algorithm::piso ? std::string("once per step")
                                                               : fmt::format("relax {}", p.relax_turb))
           : std::string("turbulence  off (laminar)\n");
  const fluid::GridShape shape{p.axes[0].n, p.axes[1].n, p.dim == 3 ? p.axes[2].n : 1};
  s += fmt::format("linear      momentum {}\n", describe_linear_solver(p.momentum_solver, shape));
  s += fmt::format("            pressure {}\n", describe_linear_solver(p.pressure_solver, shape, p.correctors));
  if (p.turbulence == fluid::TurbulenceModel::k_epsilon)
    s += fmt::format("            k, eps   {}\n", describe_linear_solver(p.turbulence_solver, shape));
  return s;
}

/// Sources with velocity = "inlet": each particle gets the velocity of the (first) inlet side's
/// profile at its position, normal to that side and into the domain (the seed scene's start-up
/// particles "with the local fluid velocity" at the inlet section).
void set_inlet_velocities(ParticleStore& s, const std::vector<InitSource>& sources,
                          const std::vector<seeding::IdRange>& ranges, const fluid::FluidParams& fp) {
  int side = -1;
  for (int k = 0; k < 2 * fp.dim && side < 0; ++k)
    if (fp.boundary[static_cast<std::size_t>(k)].kind == fluid::BoundaryKind::inlet) side = k;
  for (std::size_t src = 0; src < sources.size(); ++src) {
    const bool from_inlet = std::visit(
        [](const auto& h) {
          if constexpr (requires { h.velocity; }) return h.velocity.from_inlet;
          else return false;
        },
        sources[src].how);
    if (!from_inlet) continue;
    if (side < 0) throw std::invalid_argument(sources[src].origin + ": velocity = \"inlet\" needs a fluid inlet side");
    const fluid::InletParams& in = fp.boundary[static_cast<std::size_t>(side)].inlet;
    const int normal = side / 2;
    const double sign = side % 2 == 0 ? 1.0 : -1.0;
    // Ids are placement indices (seeding.hpp), so the store index of id k is k.
    for (std::uint64_t id = ranges[src].first; id < ranges[src].second; ++id) {
      const auto i = static_cast<std::size_t>(id);
      Vec3d v{};
      v[normal] = sign * fluid::inlet_speed(in, s.x[static_cast<std::size_t>(in.axis)][i]);
      s.set_velocity(i, v);
    }
  }
}

/// Refuses a particle that reaches into a solid cell of the fluid grid: particles do not collide
/// with solid cells, so one placed there would start inside the solid. The parser keeps random and
/// lattice regions clear of [[fluid.solid]] boxes; this catches lines and lists (and any source)
/// after seeding, naming the particle and the cell.
void refuse_particles_in_solids(const ParticleStore& s, const std::vector<InitSource>& sources,
                                const std::vector<seeding::IdRange>& ranges, const fluid::FluidSolver& fs) {
  const fluid::Grid& g = fs.grid();
  const fluid::Topology& topo = fs.topology();
  if (topo.fluid_cells() == g.cells()) return;
  // The cells along axis d that [a, b] touches: the first index whose high face is above a, up
  // to the last whose low face is below b.
  const auto cells_touching = [&](int d, double a, double b) {
    int lo = 0, hi = g.n(d) - 1;
    for (int step = g.n(d); step > 0; step /= 2)
      while (lo + step <= g.n(d) - 1 && g.face(d, lo + step) <= a) lo += step;
    for (int step = g.n(d); step > 0; step /= 2)
      while (hi - step >= 0 && g.face(d, hi - step + 1) >= b) hi -= step;
    return std::pair(lo, std::max(lo, hi));
  };
  for (std::size_t src = 0; src < sources.size(); ++src)
    for (std::uint64_t id = ranges[src].first; id < ranges[src].second; ++id) {
      const auto i = static_cast<std::size_t>(id);   // ids are placement indices
      const Vec3d x{s.x[0][i], s.x[1][i], s.x[2][i]};
      const double r = 0.5 * s.d[i];
      std::array<std::pair<int, int>, 3> span{};
      for (int d = 0; d < g.dim(); ++d) span[d] = cells_touching(d, x[d] - r, x[d] + r);
      for (int k = span[2].first; k <= span[2].second; ++k)
        for (int j = span[1].first; j <= span[1].second; ++j)
          for (int c0 = span[0].first; c0 <= span[0].second; ++c0) {
            const int c = g.index(c0, j, k);
            if (!topo.solid(c)) continue;
            double dist2 = 0.0;   // from the centre to the cell's box, over the grid's axes
            const int idx[3] = {c0, j, k};
            for (int d = 0; d < g.dim(); ++d) {
              const double gap = std::max({g.face(d, idx[d]) - x[d], 0.0, x[d] - g.face(d, idx[d] + 1)});
              dist2 += gap * gap;
            }
            if (dist2 >= r * r) continue;
            throw seeding::SeedingError(fmt::format(
                "{}: particle {} of the source (id {}) at ({:.6g}, {:.6g}, {:.6g}) {} the solid cell ({}) of the "
                "fluid grid ([[fluid.solid]]; particles do not collide with solid cells)",
                sources[src].origin, id - ranges[src].first, id, x.x, x.y, x.z,
                dist2 == 0.0 ? "lies in" : "reaches into",
                g.dim() == 3 ? fmt::format("{}, {}, {}", c0, j, k) : fmt::format("{}, {}", c0, j)));
          }
    }
}

/// Explicit Euler with drag is unstable for a kick longer than 2 tau_p, tau_p = m / beta: the
/// error grows by |1 - h/tau_p| per kick, and each step has two kicks of h = dt/2, so the step
/// limit is 4 tau_p. beta is smallest at zero slip and alpha_f = 1 for every law offered (it grows
/// with slip and as alpha_f falls), so dt > 4 m/beta(0) for the smallest particle is an
/// instability for sure: refused here, with the limit, instead of a silent blow-up. (Nonlinear drag
/// can diverge below it: 3.2 tau_p measured for Schiller-Naumann settling.)
void refuse_unstable_explicit_euler(const Scene& sc, const CaseParams& p) {
  if (!std::holds_alternative<integrate::ExplicitEuler>(sc.integrator) || sc.particles.size() == 0) return;
  const double dt = p.coupling ? p.run.dt / p.coupling->substeps : p.run.dt;
  std::visit(
      [&](const auto& law) {
        if constexpr (!drag::is_null_v<std::decay_t<decltype(law)>>) {
          double tau = std::numeric_limits<double>::infinity(), d_at = 0.0;
          for (std::size_t i = 0; i < sc.particles.size(); ++i) {
            const double d = sc.particles.d[i];
            const double m = sc.kick.rho_p * std::numbers::pi * d * d * d / 6.0;
            const double t = m / law.beta(0.0, 1.0, sc.fluid.rho_f, sc.fluid.mu_f, d);
            if (t < tau) tau = t, d_at = d;
          }
          if (dt > 4.0 * tau)
            throw std::invalid_argument(fmt::format(
                "particles.integrator = \"explicit_euler\" is unstable here: the particle step {} s exceeds "
                "4 tau_p = {:.4g} s (each half-step kick must stay below 2 tau_p; tau_p = m / beta at zero "
                "slip of the smallest particle, d = {} m); use integrator = \"exponential\" (stable for any "
                "step) or a step below {:.4g} s",
                dt, 4.0 * tau, d_at, 4.0 * tau));
        }
      },
      sc.drag);
}

}  // namespace

std::uint64_t Scene::step_count() const noexcept {
  // Tolerance: t_end a whole multiple of dt up to round-off must not get a sliver of a last step.
  return static_cast<std::uint64_t>(std::ceil(run.t_end / run.dt * (1.0 - 1e-12)));
}

std::size_t Scene::memory_estimate() const noexcept {
  return particles.bytes() + (collisions ? engine_bytes_per_particle * particles.size() : 0) +
         (fluid_solver ? fluid_bytes_per_cell(fluid_solver->params()) *
                             static_cast<std::size_t>(fluid_solver->grid().cells())
                       : 0);
}

std::string Scene::describe() const {
  const char* axis_name = "xyz";
  std::string periodic;
  for (int k = 0; k < 3; ++k)
    if (domain.periodic(k)) periodic += axis_name[k];
  std::string s;
  s += fmt::format("case        {}\n", name);
  s += fmt::format("domain      [{}, {}, {}] .. [{}, {}, {}] m, {}, periodic: {}\n", domain.lo.x, domain.lo.y,
                   domain.lo.z, domain.hi.x, domain.hi.y, domain.hi.z, domain.planar ? "planar (2D)" : "3D",
                   periodic.empty() ? "none" : periodic);
  if (particles.size() > 0) s += fmt::format("walls       e = {}, mu = {}\n", domain.wall.e, domain.wall.mu);
  s += fmt::format("time        t_end = {} s, dt = {} s, {} steps, snapshots every {}\n", run.t_end, run.dt,
                   step_count(), run.output_interval > 0 ? fmt::format("{} s", run.output_interval) : "start/end");
  if (particles.size() > 0)
    s += fmt::format("body accel  [{}, {}, {}] m/s^2\n", kick.accel.x, kick.accel.y, kick.accel.z);
  if (fluid_solver) {
    s += describe_fluid_solver(*fluid_solver, steady_tol);
    if (average)
      s += fmt::format("average     velocity, pressure, alpha_f{} over t in [{}, {}] s (trapezoidal in time)\n",
                       std::holds_alternative<fluid::KEpsilon>(fluid_solver->turbulence()) ? ", k, mu_t" : "",
                       average->start, average->end);
  }
  else if (has_fluid)
    s += fmt::format("fluid       quiescent, rho_f = {} kg/m^3, mu_f = {} Pa s, buoyancy {}\n", fluid.rho_f, fluid.mu_f,
                     buoyancy ? "on (acceleration above is g (1 - rho_f/rho_p))" : "off");
  else
    s += "fluid       off\n";
  if (fluid_solver && particles.size() == 0) {
    s += "particles   none\n";
    s += fmt::format("memory      about {}\n", human_bytes(memory_estimate()));
    return s;
  }
  s += fmt::format("drag        {}{}\n", law_name(drag), has_fluid ? fmt::format(", integrator {}", law_name(integrator)) : "");
  // Printed only when on: a case without these keys describes itself as before.
  if (added_mass)
    s += fmt::format("added mass  on: C_A rho_f = {} kg/m^3, inertia (rho_p + C_A rho_f) V, force C_A rho_f V Du_f/Dt{}\n",
                     kick.rho_added, fluid_solver ? "" : " (zero: the fluid is at rest)");
  if (!std::holds_alternative<lift::NoLift>(lift)) s += fmt::format("lift        {} (explicit in the kick)\n", law_name(lift));
  if (collisions) {
    const CollisionParams& c = collisions->params();
    s += fmt::format("collisions  on: e = {}, mu = {}, TC model {}\n", c.pp.e, c.pp.mu,
                     c.tc > 0 ? fmt::format("tc = {} s", c.tc) : "off");
  } else {
    s += "collisions  off (free flight with wall bounces)\n";
  }
  if (coupler) {
    const CouplingParams& c = coupler->params();
    const char* mode = c.mode == CouplingMode::one_way ? "one-way (the fluid moves the particles; nothing deposited)"
                       : c.mode == CouplingMode::two_way ? "two-way (drag reaction and alpha_f deposited)"
                                                         : "four-way (two-way plus particle-particle collisions)";
    s += fmt::format("coupling    {}, tent kernel half-width {} m, {} particle step(s) per fluid step, drag reaction {}, "
                     "alpha_f floor {}\n",
                     mode, coupler->kernel_width(), c.substeps, c.semi_implicit ? "semi-implicit" : "explicit",
                     c.alpha_floor);
    s += fmt::format("            pressure-gradient force (buoyancy) {}\n",
                     buoyancy ? "on: -grad p / rho_p of the solved pressure" : "off");
  }
  if (erosion) {
    constexpr const char* sides[6] = {"x_lo", "x_hi", "y_lo", "y_hi", "z_lo", "z_hi"};
    std::string walls;
    for (int w = 0; w < 6; ++w) {
      const int axis = w / 2;
      const auto k = static_cast<std::size_t>(w);
      if (domain.periodic(axis) || (domain.planar && axis == 2) || erosion->excluded[k]) continue;
      const WallErosionLaw& law = erosion->walls[k];
      walls += fmt::format("{}{} {}{}", walls.empty() ? "" : ", ", sides[w], erosion_model_name(law.model),
                           law.material.empty() ? std::string() : fmt::format(" ({})", law.material));
    }
    s += fmt::format("erosion     {}; bins: {}; wear.h5 at the end of the run\n", walls.empty() ? "no walls" : walls,
                     fluid_solver ? std::string("the fluid cells along each wall") : fmt::format("about {} m", erosion->bin));
  }
  std::string fields;
  for (const std::string& f : particles.field_names()) fields += (fields.empty() ? "" : ", ") + f;
  s += fmt::format("particles   {}, rho_p = {} kg/m^3, fields: {}\n", particles.size(), kick.rho_p, fields);
  s += fmt::format("memory      about {}\n", human_bytes(memory_estimate()));
  return s;
}

Scene build_scene(const CaseParams& p) {
  Scene sc;
  sc.name = p.name;
  sc.run = p.run;
  sc.domain = p.domain;
  sc.has_fluid = p.fluid.has_value();
  sc.buoyancy = sc.has_fluid && p.particles.buoyancy;
  sc.drag = sc.has_fluid ? p.particles.drag : DragChoice{drag::NoDrag{}};
  sc.integrator = p.particles.integrator;
  if (sc.has_fluid) {
    sc.fluid.rho_f = p.fluid->density;
    sc.fluid.mu_f = p.fluid->viscosity;
    sc.fluid.u_f = {};
    sc.fluid.alpha_f = 1.0;
  }
  sc.kick.rho_p = p.particles.density;
  sc.added_mass = sc.has_fluid && p.particles.added_mass;
  if (sc.added_mass) sc.kick.rho_added = p.particles.added_mass_coefficient * sc.fluid.rho_f;
  const bool solved = p.fluid && p.fluid->solved();
  // With a solved fluid the pressure-gradient force comes from the solved pressure (coupler).
  const double reduce = sc.buoyancy && !solved ? 1.0 - sc.fluid.rho_f / p.particles.density : 1.0;
  sc.kick.accel = p.gravity * reduce;

  FieldSet fields;
  const bool pp_friction = p.particles.collisions && p.particles.collisions->pp.mu > 0.0;
  fields.omega = pp_friction || p.domain.wall.mu > 0.0;
  fields.fluid_at_p = p.coupling.has_value();   // the quiescent fluid is uniform: no arrays
  // A solved fluid's acceleration and vorticity at the particles, for added mass and lift.
  if (fields.fluid_at_p) {
    sc.lift = p.particles.lift;
    fields.fluid_accel_at_p = sc.added_mass;
    fields.vorticity_at_p = !std::holds_alternative<lift::NoLift>(sc.lift);
  }
  sc.particles = ParticleStore(fields);
  const std::vector<seeding::IdRange> ranges = seeding::seed_particles(sc.particles, p.particles.init, sc.domain);
  sc.origins.source_ids.assign(ranges.begin(), ranges.end());
  if (p.trajectories.any()) {
    sc.tracked_ids = seeding::trajectory_ids(p.trajectories, ranges);
    sc.track_every = p.trajectories.every;
    sc.origins.trajectory_sources = p.trajectories.sources;
    sc.origins.random_source = p.trajectories.random_source;
    sc.origins.random_count = p.trajectories.random_count;
  }

  if (p.fluid && p.fluid->solved()) {
    sc.fluid_solver = std::make_unique<fluid::FluidSolver>(*p.fluid->solver);
    refuse_particles_in_solids(sc.particles, p.particles.init, ranges, *sc.fluid_solver);
    sc.steady_tol = p.fluid->steady_tol;
    sc.average = p.fluid->average;
  }
  if (p.coupling && sc.fluid_solver) {
    sc.coupler = std::make_unique<coupling::Coupler>(*sc.fluid_solver, *p.coupling, p.particles.density, sc.buoyancy,
                                                     sc.kick.rho_added, sc.particles.fields());
    if (!sc.particles.fields().fluid_at_p) throw std::logic_error("build_scene: coupled store without fluid fields");
  }
  sc.collision_statistics = p.collision_statistics;
  sc.erosion = p.erosion;
  if (sc.fluid_solver) set_inlet_velocities(sc.particles, p.particles.init, ranges, sc.fluid_solver->params());

  refuse_unstable_explicit_euler(sc, p);

  if (p.particles.collisions) {
    CollisionParams cp;
    cp.pp = p.particles.collisions->pp;
    cp.rho_p = p.particles.density;
    cp.tc = p.particles.collisions->tc;
    cp.max_events_per_step = p.particles.collisions->max_events_per_step;
    cp.contact_speed = p.particles.collisions->contact_speed;
    cp.contact_iterations = p.particles.collisions->contact_iterations;
    cp.contact_tolerance = p.particles.collisions->contact_tolerance;
    sc.collisions = std::make_unique<CollisionEngine>(sc.domain, cp);
  }
  return sc;
}

}  // namespace sluice
