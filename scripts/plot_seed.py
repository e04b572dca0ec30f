#!/usr/bin/python3
"""Figures of the seed scene (cases/sudden_expansion): the seed paper's Figs. 3-6 and two more.

    /usr/bin/python3 scripts/plot_seed.py [OUT] [--case CASE.toml]

OUT is the output folder of `sluice run` (default out/sudden_expansion). Writes into OUT/figures/:

    fig3_initial_positions.png     particles of snapshot_000000.h5, coloured by init source
    fig4_positions_speed.png       particles of the last snapshot, coloured by speed |u|
    fig5_startup_trajectories.png  trajectories.h5: paths of the particles of the sources listed
                                   in [trajectories] sources (the 100 start-up particles)
    fig6_random_trajectories.png   trajectories.h5: paths of the randomly drawn particles
    fluid_velocity.png             last snapshot's fluid speed with streamlines (quiver on a
                                   stretched grid) and the recirculation zone u < 0 outlined
    wall_impacts.png               collisions.h5: histograms of impact angle, normal and
                                   tangential speed, and of where the bottom wall is hit

File layouts: docs/output.md. Everything is read from OUT, so a moved or copied output folder
draws every figure: the domain and the step from OUT/case.toml (the copy of the case file that
sluice writes), each source's id range from OUT/provenance.json, and which tracked ids are
start-up and which random particles from trajectories.h5 (/listed). --case overrides the case
file; output folders written before sluice kept these fall back to the case file's source sizes
(ids are consecutive per source from 0) and to cases/<name>/case.toml of this repository, with
the name from OUT/summary.json (or OUT's folder name); without any, fig5 shows every tracked
particle and fig6 is skipped. A missing file or dataset skips its figure with a message; the
others are still drawn. Needs numpy, h5py and matplotlib. Lengths are plotted in mm.
"""
import argparse
import json
import sys
from pathlib import Path

missing = []
try:
    import numpy as np
except ImportError:
    missing.append("numpy")
try:
    import h5py
except ImportError:
    missing.append("h5py")
try:
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection
except ImportError:
    missing.append("matplotlib")
if missing:
    sys.exit(
        "plot_seed.py needs numpy, h5py and matplotlib; missing: {} (Debian: apt-get install {}; or pip install {})".format(
            ", ".join(missing), " ".join("python3-" + m for m in missing), " ".join(missing)
        )
    )
import tomllib  # standard library from Python 3.11

MM = 1e3  # m -> mm


class Skip(Exception):
    """A figure that cannot be drawn (missing file or dataset): reported, the others go on."""


def need(path):
    if not path.is_file():
        raise Skip("{} not found".format(path))
    return path


def dataset(f, name):
    if name not in f:
        raise Skip("{} has no {}".format(f.filename, name))
    return f[name][()]


def snapshots(out):
    files = sorted(out.glob("snapshot_[0-9][0-9][0-9][0-9][0-9][0-9].h5"))
    if not files:
        raise Skip("no snapshot_NNNNNN.h5 in {}".format(out))
    return files


def snapshot_time(f):
    return float(f.attrs["time"]) if "time" in f.attrs else float("nan")


# ------------------------------------------------------------------------------------------------
# The case: domain box and each source's id range.


class Case:
    def __init__(self, path):
        self.path = path
        self.lo = self.hi = None
        self.periodic = [False, False, False]
        self.ranges = []        # [first, last) ids per [[particles.init]] source, as far as known
        self.traj_sources = []  # 1-based source indices of [trajectories] sources
        self.step_top = None    # y of the top of the step under the inlet pipe, if a power-law inlet
        if path is None:
            return
        with open(path, "rb") as fh:
            c = tomllib.load(fh)
        dom = c.get("domain", {})
        self.lo, self.hi = dom.get("lo"), dom.get("hi")
        self.periodic = dom.get("periodic", self.periodic)
        first = 0
        for src in c.get("particles", {}).get("init", []):
            kind = src.get("kind")
            if kind in ("random", "line"):
                n = src.get("count")
            elif kind == "list":
                n = len(src.get("positions", []))
            else:  # lattice: count = 0 fills every site, which only the seeding knows
                n = src.get("count") or None
            if not isinstance(n, int):
                break  # later ranges unknown
            self.ranges.append((first, first + n))
            first += n
        self.traj_sources = c.get("trajectories", {}).get("sources", [])
        x_lo = c.get("fluid", {}).get("boundary", {}).get("x_lo", {})
        if x_lo.get("kind") == "inlet" and x_lo.get("profile") == "power_law":
            self.step_top = x_lo["axis_pos"] - x_lo["radius"]

    def use_provenance(self, out):
        """Source id ranges from OUT/provenance.json, when sluice wrote one (exact for every kind)."""
        prov = out / "provenance.json"
        if not prov.is_file():
            return
        try:
            p = json.loads(prov.read_text())
        except (ValueError, OSError):
            return
        sources = p.get("sources")
        if not self.traj_sources:
            self.traj_sources = p.get("trajectories", {}).get("sources", [])
        if isinstance(sources, list) and sources:
            self.ranges = [(s["first_id"], s["first_id"] + s["count"]) for s in sources]

    def source_of(self, ids):
        """1-based source index of each id (0 where unknown)."""
        s = np.zeros(len(ids), dtype=int)
        for k, (a, b) in enumerate(self.ranges):
            s[(ids >= a) & (ids < b)] = k + 1
        return s

    def listed(self, ids):
        """Mask of the ids that belong to the [trajectories] sources; None if that is unknown."""
        if not self.traj_sources or any(k > len(self.ranges) for k in self.traj_sources):
            return None
        return np.isin(self.source_of(ids), self.traj_sources)


def find_case(out, explicit):
    if explicit:
        return Path(explicit)
    if (out / "case.toml").is_file():  # the copy sluice keeps in its output folder
        return out / "case.toml"
    name = out.resolve().name
    summary = out / "summary.json"
    if summary.is_file():
        try:
            name = json.loads(summary.read_text()).get("case", name)
        except (ValueError, OSError):
            pass
    candidate = Path(__file__).resolve().parent.parent / "cases" / name / "case.toml"
    return candidate if candidate.is_file() else None


# ------------------------------------------------------------------------------------------------
# Drawing helpers.


def box_of(case, xy):
    """Domain box in m: from the case, else the particles' extent."""
    if case.lo and case.hi:
        return case.lo[0], case.hi[0], case.lo[1], case.hi[1]
    return xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max()


def frame(ax, case, box, title):
    x0, x1, y0, y1 = (v * MM for v in box)
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.3", lw=0.8)
    if case.step_top is not None:  # the step face under the inlet pipe
        ax.plot([x0, x0], [y0, case.step_top * MM], color="k", lw=3)
    ax.set_xlim(x0 - 0.01 * (x1 - x0), x1 + 0.01 * (x1 - x0))
    ax.set_ylim(y0 - 0.03 * (y1 - y0), y1 + 0.03 * (y1 - y0))
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title, fontsize=10)


def wide_figure(box, extra_height=0.0):
    w = 13.0
    aspect = (box[3] - box[2]) / max(box[1] - box[0], 1e-30)
    return plt.figure(figsize=(w, max(2.0, w * aspect * 1.15 + 1.2 + extra_height)))


def discs(ax, xy, d, **kw):
    """Particles as circles of their true diameter (in data units)."""
    col = EllipseCollection(d * MM, d * MM, np.zeros(len(d)), units="xy", offsets=xy * MM,
                            offset_transform=ax.transData, **kw)
    ax.add_collection(col)
    return col


def read_particles(path):
    with h5py.File(need(path), "r") as f:
        if "particles" not in f:
            raise Skip("{} has no /particles".format(path))
        return (dataset(f, "particles/id"), dataset(f, "particles/position"), dataset(f, "particles/velocity"),
                dataset(f, "particles/diameter"), snapshot_time(f))


def save(fig, path):
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    print("wrote", path)


# ------------------------------------------------------------------------------------------------
# The figures.


def fig3(out, figs, case):
    ids, x, _, d, t = read_particles(out / "snapshot_000000.h5")
    box = box_of(case, x)
    fig = wide_figure(box)
    ax = fig.add_subplot()
    src = case.source_of(ids)
    colours = ["0.5", "tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple"]
    for k in np.unique(src):
        sel = src == k
        label = "source {} ({} particles)".format(k, sel.sum()) if k > 0 else "{} particles".format(sel.sum())
        discs(ax, x[sel, :2], d[sel], facecolors=colours[k % len(colours)], edgecolors="none")
        ax.plot([], [], "o", color=colours[k % len(colours)], label=label)  # legend proxy
    frame(ax, case, box, "Initial particle positions, t = {:.3g} s (paper Fig. 3)".format(t))
    ax.legend(loc="upper right", fontsize=8)
    save(fig, figs / "fig3_initial_positions.png")


def fig4(out, figs, case):
    last = snapshots(out)[-1]
    _, x, u, d, t = read_particles(last)
    speed = np.linalg.norm(u, axis=1)
    box = box_of(case, x)
    fig = wide_figure(box)
    ax = fig.add_subplot()
    col = discs(ax, x[:, :2], d, cmap="viridis", edgecolors="none")
    col.set_array(speed)
    col.set_clim(0.0, max(speed.max(), 1e-12))
    fig.colorbar(col, ax=ax, label="|u_p| [m/s]", fraction=0.03, pad=0.01)
    frame(ax, case, box, "Particle positions and speed, t = {:.4g} s ({}; paper Fig. 4)".format(t, last.name))
    save(fig, figs / "fig4_positions_speed.png")


def read_trajectories(out):
    """Times, ids, positions and the /listed group mask (None in files without it)."""
    with h5py.File(need(out / "trajectories.h5"), "r") as f:
        t, ids, x = dataset(f, "time"), dataset(f, "id"), dataset(f, "position")
        listed = f["listed"][()].astype(bool) if "listed" in f else None
    if x.ndim != 3 or x.shape[0] != len(t) or x.shape[1] != len(ids):
        raise Skip("trajectories.h5: /position has shape {}, expected (M, K, 3)".format(x.shape))
    return t, ids, x, listed


def paths(ax, x, length_x):
    """One line per particle; a jump of more than half the box in x (the periodic wrap) breaks it."""
    cmap = plt.get_cmap("turbo")
    k_n = x.shape[1]
    for k in range(k_n):
        p = x[:, k, :2] * MM
        jump = np.abs(np.diff(p[:, 0])) > 0.5 * length_x * MM
        if jump.any():
            p = np.insert(p, np.nonzero(jump)[0] + 1, np.nan, axis=0)
        ax.plot(p[:, 0], p[:, 1], lw=0.6, color=cmap(k / max(k_n - 1, 1)))
        ok = np.isfinite(x[:, k, 0])
        if ok.any():
            first = np.argmax(ok)
            ax.plot(x[first, k, 0] * MM, x[first, k, 1] * MM, "o", ms=2, color="k")


def trajectory_figure(out, figs, case, which):
    t, ids, x, listed = read_trajectories(out)
    if listed is None:
        listed = case.listed(ids)
    if which == "startup":
        sel = listed if listed is not None else np.ones(len(ids), dtype=bool)
        name = "fig5_startup_trajectories.png"
        title = ("Trajectories of the {} particles of source(s) {} (start-up particles; paper Fig. 5)".format(
            sel.sum(), ", ".join(map(str, case.traj_sources))) if listed is not None
            else "Trajectories of all {} tracked particles (groups unknown: no case file)".format(sel.sum()))
    else:
        if listed is None:
            raise Skip("which tracked ids are random is unknown without the case's [trajectories] sources")
        sel = ~listed
        name = "fig6_random_trajectories.png"
        title = "Trajectories of {} randomly chosen particles (paper Fig. 6)".format(sel.sum())
    if not sel.any():
        raise Skip("no tracked particle in this group")
    finite = x[np.isfinite(x[:, :, 0])]
    box = box_of(case, finite.reshape(-1, 3))
    fig = wide_figure(box)
    ax = fig.add_subplot()
    paths(ax, x[:, sel, :], box[1] - box[0])
    frame(ax, case, box, "{}, t = {:.3g} .. {:.3g} s (dots: first sample)".format(title, t[0], t[-1]))
    save(fig, figs / name)


def fluid_velocity(out, figs, case):
    last = snapshots(out)[-1]
    with h5py.File(last, "r") as f:
        if "fluid" not in f:
            raise Skip("{} has no /fluid".format(last))
        xf, yf = dataset(f, "fluid/x_faces"), dataset(f, "fluid/y_faces")
        vel = dataset(f, "fluid/velocity")
        mask = dataset(f, "fluid/mask") if "fluid/mask" in f else np.ones(len(vel), dtype=np.uint8)
        t = snapshot_time(f)
    nx, ny = len(xf) - 1, len(yf) - 1
    if vel.shape[0] % (nx * ny) != 0:
        raise Skip("fluid velocity has {} rows, not a multiple of {} x {} cells".format(vel.shape[0], nx, ny))
    nz = vel.shape[0] // (nx * ny)
    # Cell c = i + nx (j + ny k): reshape to (nz, ny, nx); plot the first z layer (2D: the only one).
    u = vel[:, 0].reshape(nz, ny, nx)[0].astype(float)
    v = vel[:, 1].reshape(nz, ny, nx)[0].astype(float)
    solid = mask.reshape(nz, ny, nx)[0] == 0
    u[solid] = np.nan
    v[solid] = np.nan
    speed = np.hypot(u, v)
    xc, yc = 0.5 * (xf[1:] + xf[:-1]) * MM, 0.5 * (yf[1:] + yf[:-1]) * MM
    box = (xf[0], xf[-1], yf[0], yf[-1])
    fig = wide_figure(box)
    ax = fig.add_subplot()
    pc = ax.pcolormesh(xf * MM, yf * MM, speed, cmap="viridis", shading="flat")
    fig.colorbar(pc, ax=ax, label="|u_f| [m/s]", fraction=0.03, pad=0.01)
    uniform = np.allclose(np.diff(xc), np.diff(xc)[0], rtol=1e-6) and np.allclose(np.diff(yc), np.diff(yc)[0], rtol=1e-6)
    if uniform and nx > 1 and ny > 1:
        ax.streamplot(xc, yc, np.nan_to_num(u), np.nan_to_num(v), color="w", linewidth=0.5, density=(4, 1), arrowsize=0.6)
    else:  # streamplot needs an evenly spaced grid: arrows on a subsample instead
        sx, sy = max(1, nx // 40), max(1, ny // 10)
        ax.quiver(xc[::sx], yc[::sy], u[::sy, ::sx], v[::sy, ::sx], color="w", width=0.0015)
    if np.nanmin(u) < 0.0 < np.nanmax(u):
        ax.contour(xc, yc, u, levels=[0.0], colors="r", linewidths=1.2)
        ax.plot([], [], color="r", label="u = 0: edge of the recirculation zone (u < 0 inside)")
        ax.legend(loc="upper right", fontsize=8)
    frame(ax, case, box, "Fluid velocity, t = {:.4g} s ({})".format(t, last.name))
    save(fig, figs / "fluid_velocity.png")


def wall_impacts(out, figs, case):
    with h5py.File(need(out / "collisions.h5"), "r") as f:
        g = "wall_impacts/"
        angle, vn, vt = dataset(f, g + "angle"), dataset(f, g + "normal_speed"), dataset(f, g + "tangential_speed")
        wall, pos = dataset(f, g + "wall"), dataset(f, g + "position")
    if len(angle) == 0:
        raise Skip("collisions.h5 records no particle-wall impact")
    fig, axs = plt.subplots(1, 4, figsize=(16, 3.6))
    axs[0].hist(np.degrees(angle), bins=45, range=(0, 90), color="tab:blue")
    axs[0].set_xlabel("impact angle [deg] (0 grazing, 90 head-on)")
    axs[1].hist(vn, bins=50, color="tab:orange")
    axs[1].set_xlabel("normal speed [m/s]")
    axs[2].hist(vt, bins=50, color="tab:green")
    axs[2].set_xlabel("tangential speed [m/s]")
    for ax in axs[:3]:
        ax.set_ylabel("impacts")
    bottom = wall == 2  # side codes: 0 x-lo, 1 x-hi, 2 y-lo, 3 y-hi, 4 z-lo, 5 z-hi
    if bottom.any():
        axs[3].hist(pos[bottom, 0] * MM, bins=50, color="tab:red")
        axs[3].set_xlabel("x of the impacts on the bottom wall y = lo [mm]")
        axs[3].set_ylabel("impacts")
    else:
        axs[3].set_axis_off()
        axs[3].text(0.5, 0.5, "no impact on the bottom wall", ha="center", va="center")
    sides = ["x-lo", "x-hi", "y-lo", "y-hi", "z-lo", "z-hi"]
    per_wall = ", ".join("{} {}".format(sides[w] if 0 <= w < 6 else "plane {}".format(w - 6), n)
                         for w, n in zip(*np.unique(wall, return_counts=True)))
    fig.suptitle("Particle-wall impacts: {} ({})".format(len(angle), per_wall), fontsize=10)
    fig.tight_layout()
    save(fig, figs / "wall_impacts.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", nargs="?", default="out/sudden_expansion", help="output folder of sluice run")
    ap.add_argument("--case", help="the case file (default: cases/<name>/case.toml of this repository)")
    args = ap.parse_args()
    out = Path(args.out)
    if not out.is_dir():
        sys.exit("plot_seed.py: output folder {} not found (run: sluice run cases/sudden_expansion/case.toml)".format(out))
    case_path = find_case(out, args.case)
    try:
        case = Case(case_path)
    except (OSError, tomllib.TOMLDecodeError) as e:
        print("plot_seed.py: cannot read the case file {} ({}): source groups unknown".format(case_path, e))
        case = Case(None)
    if case_path is None:
        print("plot_seed.py: no case file found (give --case): source groups unknown")
    case.use_provenance(out)
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    drawn = 0
    for name, draw in [("fig3_initial_positions", fig3), ("fig4_positions_speed", fig4),
                       ("fig5_startup_trajectories", lambda o, f, c: trajectory_figure(o, f, c, "startup")),
                       ("fig6_random_trajectories", lambda o, f, c: trajectory_figure(o, f, c, "random")),
                       ("fluid_velocity", fluid_velocity), ("wall_impacts", wall_impacts)]:
        try:
            draw(out, figs, case)
            drawn += 1
        except Skip as e:
            print("skipping {}: {}".format(name, e))
        except (OSError, KeyError, ValueError) as e:  # unreadable or malformed file
            print("skipping {}: {}: {}".format(name, type(e).__name__, e))
    print("{} of 6 figures in {}".format(drawn, figs))


if __name__ == "__main__":
    main()
