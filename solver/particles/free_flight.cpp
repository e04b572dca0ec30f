// Free flight with exact wall bounces: see free_flight.hpp.
#include "solver/particles/free_flight.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <omp.h>

#include "kernels/collision/contact_time.hpp"
#include "kernels/collision/hard_sphere.hpp"

namespace sluice {

namespace {

/// Wraps c into [lo, hi) in one step (a fast particle may cross a periodic box many times).
double wrap_periodic(double c, double lo, double hi) {
  const double len = hi - lo;
  double w = c - len * std::floor((c - lo) / len);
  // floor can land on hi by round-off when c is just below lo.
  if (w >= hi) w -= len;
  if (w < lo) w = lo;
  return w;
}

/// Safety cap on wall bounces of one particle in one step: with e_w = 1 a particle bounces
/// |u| dt / (L - d) times; a million means a speed no physical scene has. Past it the particle
/// stays where it is for the rest of the step (still inside the box).
constexpr int max_bounces = 1000000;

}  // namespace

FreeFlightStats free_flight(ParticleStore& s, const Domain& dom, double dt, CollisionRecorder* rec, double t) {
  const std::size_t n = s.size();
  const bool rot = s.fields().omega;
  // Walls: the two planes of each non-periodic axis (not z in a planar domain, where u_z = 0).
  int wall_axes[3];
  int n_wall_axes = 0;
  for (int k = 0; k < 3; ++k)
    if (!dom.periodic(k) && !(dom.planar && k == 2)) wall_axes[n_wall_axes++] = k;

  std::size_t hits = 0;
  // Below a few thousand particles waking the thread team costs more than the sweep itself.
  constexpr std::size_t parallel_from = 4096;
  if (rec) rec->begin_drift(omp_get_max_threads());
  const double rho = rec ? rec->density() : 0.0;
#pragma omp parallel for schedule(static) reduction(+ : hits) if (n >= parallel_from)
  for (std::size_t i = 0; i < n; ++i) {
    Vec3d x = s.position(i);
    Vec3d u = s.velocity(i);
    Vec3d w = rot ? s.angular(i) : Vec3d{};
    const double r = 0.5 * s.d[i];
    double left = dt;
    double flown = 0.0;  // time since the start of the step (stamps the records)
    for (int bounce = 0; bounce < max_bounces && left > 0.0; ++bounce) {
      // Earliest wall contact among the walls this particle moves towards.
      double t_hit = collision::no_contact;
      int hit_axis = -1;
      bool hit_hi = false;
      for (int a = 0; a < n_wall_axes; ++a) {
        const int k = wall_axes[a];
        const double t_lo = collision::wall_contact_time(x[k] - dom.lo[k] - r, u[k]);
        const double t_hi = collision::wall_contact_time(dom.hi[k] - x[k] - r, -u[k]);
        if (t_lo < t_hit) t_hit = t_lo, hit_axis = k, hit_hi = false;
        if (t_hi < t_hit) t_hit = t_hi, hit_axis = k, hit_hi = true;
      }
      const double fly = std::min(t_hit, left);
      x += fly * u;
      for (int a = 0; a < n_wall_axes; ++a) {
        const int k = wall_axes[a];
        x[k] = std::clamp(x[k], dom.lo[k] + r, dom.hi[k] - r);
      }
      left -= fly;
      flown += fly;
      if (hit_axis < 0 || t_hit > fly) break;  // no wall reached in what was left of the step
      // n points from the particle towards the wall it touches.
      Vec3d nrm{};
      nrm[hit_axis] = hit_hi ? 1.0 : -1.0;
      const collision::Delta dv = collision::collide_wall(nrm, u, w, r, Vec3d{}, dom.wall);
      if (rec && dv.regime != collision::Regime::none) {  // u is still the pre-collision velocity
        const double vn = dot(u, nrm);
        const double vt = norm(u - vn * nrm);
        const double d = s.d[i];
        rec->wall_stage(omp_get_thread_num())
            .push_back(records::WallImpact{t + flown, x, vn, vt, std::atan2(vn, vt), s.id[i],
                                           rho * (std::numbers::pi / 6.0) * d * d * d,
                                           records::box_side(hit_axis, hit_hi)});
      }
      u += dv.du1;
      if (rot) w += dv.dw1;
      // An impact the operator declined (grazing, n.G0 <= 0) would be found again at t = 0:
      // cancel the normal speed towards the wall instead (it is round-off small).
      if (dv.regime == collision::Regime::none) u[hit_axis] = 0.0;
      ++hits;
    }
    for (int k = 0; k < 3; ++k)
      if (dom.periodic(k) && !(dom.planar && k == 2)) x[k] = wrap_periodic(x[k], dom.lo[k], dom.hi[k]);
    s.set_position(i, x);
    s.set_velocity(i, u);
    if (rot) s.set_angular(i, w);
  }
  if (rec) rec->finish_drift();
  return {hits};
}

}  // namespace sluice
