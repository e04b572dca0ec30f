#!/usr/bin/python3
"""Work-precision plots of bench_accuracy's tables (perf/accuracy.cpp, issue 5).

Reads DIR/<study>.csv (integrator, collisions, beds, fluid, seed, erosion: whichever exist) and writes
DIR/accuracy_<study>.png: one panel per (scenario, error metric), error against the median wall
time on log-log axes, one curve per method, each point labelled with its knob value.
Rows whose error is not finite or not positive are left out of the plot (the tables keep them).

Usage: /usr/bin/python3 scripts/plot_accuracy.py [DIR]      (default out/accuracy)
Needs matplotlib (nothing else outside the standard library).
"""
import csv
import math
import os
import sys


def need(module):
    try:
        return __import__(module)
    except ImportError:
        sys.exit(f"plot_accuracy.py: the Python package '{module}' is missing "
                 f"(Debian: apt-get install python3-{module}; or pip install {module})")


# Errors above this are "no accuracy left" (diverged explicit updates reach 1e100): not drawn,
# so that the axes show the useful range; the tables keep them.
CLIP = 1e3


def load(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def finite_positive(s):
    try:
        v = float(s)
    except ValueError:
        return None
    return v if math.isfinite(v) and v > 0 else None


def plot_study(plt, study, rows, out):
    if study == "seed":
        # The seed study's variant families (algorithm, grid, timestep) share one panel per metric:
        # they are alternative ways of buying time against the same reference run.
        rows = [dict(r, scenario="seed scene vs its reference") for r in rows if r["method"] != "reference"]
    panels = []
    for r in rows:
        key = (r["scenario"], r["metric"])
        if key not in panels:
            panels.append(key)
    ncol = min(3, len(panels))
    nrow = (len(panels) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 4.2 * nrow), squeeze=False)
    for ax, (scen, metric) in zip(axes.flat, panels):
        methods = []
        for r in rows:
            if (r["scenario"], r["metric"]) == (scen, metric) and r["method"] not in methods:
                methods.append(r["method"])
        knobs = []
        for m in methods:
            pts = []
            for r in rows:
                if (r["scenario"], r["metric"], r["method"]) != (scen, metric, m):
                    continue
                e, w = finite_positive(r["error"]), finite_positive(r["wall_s"])
                if r["knob"] not in knobs:
                    knobs.append(r["knob"])
                if e is not None and w is not None and e <= CLIP:
                    pts.append((w, e, r["value"]))
            if not pts:
                continue
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=m)
            for w, e, v in pts:
                ax.annotate(f"{float(v):.3g}", (w, e), fontsize=6, xytext=(2, 2), textcoords="offset points")
        ax.set_title(f"{study}: {scen}\n({', '.join(knobs)} labelled; errors > {CLIP:g} not drawn)", fontsize=9)
        ax.set_xlabel("wall time [s] (median, 1 thread)")
        ax.set_ylabel(metric, fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    fig.tight_layout()
    path = os.path.join(out, f"accuracy_{study}.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out/accuracy"
    matplotlib = need("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    found = False
    for study in ("integrator", "collisions", "beds", "fluid", "seed", "erosion"):
        path = os.path.join(out, f"{study}.csv")
        if os.path.exists(path):
            found = True
            plot_study(plt, study, load(path), out)
    if not found:
        sys.exit(f"plot_accuracy.py: no <study>.csv in {out} (run bench_accuracy first)")


if __name__ == "__main__":
    main()
