"""`wolfnav bench functions`: the paper's Table 3, GWO / GWO1 / GWO2 / GSGWO / PSO on Table 1's
functions with Table 2's settings (N = 50, dim = 30 (f7: 2), t_max = 500), mean and std over runs.

Run r of every optimizer on every function uses seed r. Row "gwo=evals" is GWO given, in run r,
as many iterations as gsgwo's run r needed to spend the same evaluations (GSGWO also evaluates its
offspring, ~1.75 N per iteration): the comparison at equal evaluations. `--shifted` runs the same
table on the functions moved away from the origin (testfunctions.shifted: GWO's move is drawn to
0, where f1-f6 have their minimum). Besides the table: Fig. 3 (linear against sigmoid a(k)) and the
mean convergence curves (log scale, f - f_min) as PNGs under --out.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from wolfnav.bench.report import Progress, print_table, write_json

ALGORITHMS = ("gwo", "gwo1", "gwo2", "gsgwo-paper", "gsgwo", "pso")  # gsgwo-paper: Smax 20; gsgwo: Smax 10
EQUAL_EVALS = "gwo=evals"  # GWO at gsgwo's evaluation count, run by run

# The paper's Table 3 (mean, std) read from the extracted text: every mantissa has the form d.dd,
# so "1.46 x 10-302.68" splits as 1.46e-30 | 2.68..., and each row must give six columns
# (GWO, IGWO, FMGWO, GWO1, GWO2, GSGWO). We keep GWO, GWO1, GWO2, GSGWO; the paper has no PSO.
PAPER_TABLE3 = {
    "f1": {"gwo": (1.25e-58, 1.16e-58), "gwo1": (0.0, 0.0), "gwo2": (1.47e-105, 1.36e-105), "gsgwo": (0.0, 0.0)},
    "f2": {"gwo": (1.46e-30, 1.55e-30), "gwo1": (1.56e-300, 1.82e-300), "gwo2": (2.49e-60, 1.77e-60),
           "gsgwo": (1.46e-315, 1.83e-315)},
    "f3": {"gwo": (2.96e-40, 2.87e-40), "gwo1": (0.0, 0.0), "gwo2": (3.55e-70, 2.93e-70), "gsgwo": (0.0, 0.0)},
    "f4": {"gwo": (1.24e-35, 1.67e-35), "gwo1": (1.67e-267, 2.45e-267), "gwo2": (2.33e-62, 1.73e-62),
           "gsgwo": (1.41e-298, 1.23e-298)},
    "f5": {"gwo": (0.0, 0.0), "gwo1": (0.0, 0.0), "gwo2": (0.0, 0.0), "gsgwo": (0.0, 0.0)},
    "f6": {"gwo": (1.73e-14, 1.62e-14), "gwo1": (1.55e-14, 2.13e-14), "gwo2": (1.72e-12, 1.43e-12),
           "gsgwo": (1.55e-15, 1.32e-15)},
    "f7": {"gwo": (-1.031, 0.0), "gwo1": (-1.032, 0.001), "gwo2": (-1.030, 0.01), "gsgwo": (-1.021, 0.001)},
}
COLUMNS = ["function", "algorithm", "mean", "std", "median", "best", "worst", "evals", "paper_mean", "paper_std"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=50, help="runs per optimizer and function (default 50)")
    p.add_argument("--iterations", type=int, default=500, help="t_max (default 500, Table 2)")
    p.add_argument("--population", type=int, default=50, help="N (default 50, Table 2)")
    p.add_argument("--functions", default="f1,f2,f3,f4,f5,f6,f7", help="comma-separated subset")
    p.add_argument("--shifted", action="store_true",
                   help="minimum moved from the origin to a fixed point in 80%% of the box (f1-f6; CEC 2005 style)")
    p.add_argument("--out", default="logs/bench", help="folder for JSON and PNGs (default logs/bench)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNGs")


def run_table(keys, runs: int, iterations: int, population: int, shifted: bool = False) -> dict:
    """{function: {algorithm: {"costs": [...], "curve": mean curve, "evals": mean evaluations}}}; the
    algorithms are ALGORITHMS and EQUAL_EVALS (GWO with run r of gsgwo's evaluations)."""
    from wolfnav.bench import testfunctions
    from wolfnav.planner.optimizers import optimize

    out: dict = {}
    bar = Progress(len(keys) * runs * (len(ALGORITHMS) + 1), "functions")
    for key in keys:
        fn = testfunctions.shifted(key) if shifted else testfunctions.FUNCTIONS[key]
        lower, upper = fn.bounds
        out[key] = {}
        gsgwo_evals: list[int] = []
        for alg in (*ALGORITHMS, EQUAL_EVALS):
            costs, curves, evals = [], [], []
            for seed in range(runs):
                if alg == EQUAL_EVALS:  # evaluations = N (initial pack) + N per iteration
                    r = optimize("gwo", fn.fn, lower, upper, population, max(1, gsgwo_evals[seed] // population - 1),
                                 np.random.default_rng(seed))
                else:
                    r = optimize(alg, fn.fn, lower, upper, population, iterations, np.random.default_rng(seed))
                costs.append(r.cost)
                # on gsgwo's iteration axis (equal evaluations): resampled to `iterations` points
                curves.append(r.curve[np.linspace(0, len(r.curve) - 1, iterations).round().astype(int)])
                evals.append(r.evaluations)
                bar.step(note=f"{key} {alg}")
            if alg == "gsgwo":
                gsgwo_evals = evals
            out[key][alg] = {"costs": costs, "curve": np.mean(curves, axis=0), "evals": float(np.mean(evals))}
    return out


def plot_factor(path: Path, iterations: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wolfnav.planner.optimizers import linear_factor, sigmoid_factor

    k = np.arange(iterations + 1)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(k, [linear_factor(i, iterations) for i in k], label="GWO: linear")
    ax.plot(k, [sigmoid_factor(i, iterations) for i in k], label="GSGWO: sigmoid (8), Smax = 20")
    ax.axhline(1.0, color="grey", lw=0.6, ls=":")
    ax.set(xlabel="iteration k", ylabel="convergence factor a", title="Fig. 3: convergence factors")
    ax.legend()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def plot_curves(path: Path, table: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wolfnav.bench.testfunctions import FUNCTIONS

    keys = list(table)
    cols = min(4, len(keys))
    rows = -(-len(keys) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.2 * rows), squeeze=False)
    for ax, key in zip(axes.ravel(), keys):
        fmin = FUNCTIONS[key].minimum
        for alg, v in table[key].items():
            ax.plot(np.maximum(v["curve"] - fmin, 1e-300 if fmin == 0 else 1e-16), label=alg)
        ax.set_yscale("log")
        ax.set_title(f"{key} {FUNCTIONS[key].name}", fontsize=9)
        ax.set_xlabel("iteration", fontsize=8)
    for ax in axes.ravel()[len(keys):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("mean best-so-far f - f_min (log)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(args: argparse.Namespace) -> int:
    from wolfnav.errors import InputError
    from wolfnav.bench.testfunctions import FUNCTIONS

    keys = [k.strip() for k in args.functions.split(",") if k.strip()]
    for k in keys:
        if k not in FUNCTIONS:
            raise InputError(f"unknown function {k!r} (f1 .. f7)", field="--functions")
    for name in ("runs", "iterations", "population"):
        if getattr(args, name) < (4 if name == "population" else 1):
            raise InputError(f"too small: {getattr(args, name)}", field=f"--{name}")
    table = run_table(keys, args.runs, args.iterations, args.population, args.shifted)
    rows = []
    for key in keys:
        for alg, v in table[key].items():
            c = np.array(v["costs"])
            paper = None if args.shifted else PAPER_TABLE3[key].get("gsgwo" if alg == "gsgwo-paper" else alg)
            rows.append({"function": key, "algorithm": alg, "mean": float(c.mean()), "std": float(c.std(ddof=1)) if len(c) > 1 else 0.0,
                         "median": float(np.median(c)), "best": float(c.min()), "worst": float(c.max()),
                         "evals": v["evals"], "costs": [float(x) for x in c],
                         "paper_mean": paper[0] if paper else "n/a", "paper_std": paper[1] if paper else "n/a"})
    print_table(rows, COLUMNS, title=(
        f"Table 3{' on shifted functions (minimum off the origin)' if args.shifted else ''}: {args.runs} runs, "
        f"N={args.population}, t_max={args.iterations}, dim 30 (f7: 2); f6 on [-32, 32]. gsgwo-paper: Table 2 "
        f"(Smax 20); gsgwo: Smax 10; {EQUAL_EVALS}: GWO with gsgwo's evaluations. "
        + ("The paper has no shifted table." if args.shifted
           else "Paper columns from its Table 3 (no PSO there; its GSGWO beside both of ours).")))
    out = Path(args.out)
    payload = {"runs": args.runs, "iterations": args.iterations, "population": args.population,
               "shifted": bool(args.shifted), "rows": rows,
               "curves": {k: {a: v["curve"].tolist() for a, v in t.items()} for k, t in table.items()}}
    path = write_json("functions-shifted" if args.shifted else "functions", payload, out)
    print(f"written {path}")
    if not args.no_plot:
        stem = path.with_suffix("")
        plot_factor(Path(f"{stem}-factor.png"), args.iterations)
        plot_curves(Path(f"{stem}-curves.png"), table)
        print(f"written {stem}-factor.png, {stem}-curves.png")
    return 0
