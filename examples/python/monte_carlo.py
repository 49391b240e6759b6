"""Tolerance Monte Carlo of the reference EMA: 1000 samples of examples/python/tolerances.toml
on the 40 s profile, histograms of the profile's max tracking error and of the surface-mode
damping ratio saved as PNG.

    python examples/python/monte_carlo.py                     # all cores of this machine
    python examples/python/monte_carlo.py --dask 2            # a 2-worker LocalCluster
    python examples/python/monte_carlo.py --scheduler tcp://host:8786   # an existing cluster

Needs the `ema` package (README, "Python") and matplotlib; Dask only with --dask/--scheduler.
"""

import argparse
import time
from pathlib import Path

import numpy as np

import ema

HERE = Path(__file__).resolve().parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--scenario", default="profile", choices=["profile", "step"])
    parser.add_argument("--tolerances", default=str(HERE / "tolerances.toml"))
    parser.add_argument("--dask", type=int, metavar="WORKERS", help="run on a LocalCluster")
    parser.add_argument("--scheduler", help="address of an existing Dask scheduler")
    parser.add_argument("--threads", type=int, help="local threads (default: every core)")
    parser.add_argument("--out", default=".", help="directory of the PNGs")
    args = parser.parse_args()

    tolerances = ema.load_tolerances(args.tolerances)
    started = time.perf_counter()
    if args.dask or args.scheduler:
        from dask.distributed import Client, LocalCluster  # only on this path

        cluster = (
            LocalCluster(n_workers=args.dask, threads_per_worker=1, dashboard_address=None)
            if args.dask
            else None
        )
        with Client(cluster if cluster is not None else args.scheduler) as client:
            result = ema.monte_carlo(
                tolerances, args.samples, args.scenario, args.seed, client=client
            )
        if cluster is not None:
            cluster.close()
        where = f"Dask ({args.dask or args.scheduler})"
    else:
        result = ema.monte_carlo(
            tolerances, args.samples, args.scenario, args.seed, threads=args.threads
        )
        where = f"local ({args.threads or 'all'} threads)"
    elapsed = time.perf_counter() - started
    print(
        f"{len(result)} samples of `{args.scenario}` on {where}: {elapsed:.1f} s, "
        f"{elapsed / len(result) * 1e3:.1f} ms per sample, {len(result.failed)} failed"
    )
    for index in result.failed[:5]:
        print(f"  sample {index}: {result.errors[int(index)]}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    if args.scenario == "profile":
        figures.append(("max_error_m", 1e3, "max tracking error over the profile [mm]",
                        "monte_carlo_max_error.png"))
    else:
        figures.append(("overshoot_percent", 1.0, "step overshoot [%]",
                        "monte_carlo_overshoot.png"))
    figures.append(("surface_mode_damping", 1.0, "surface-mode damping ratio ζ [-]",
                    "monte_carlo_surface_damping.png"))
    for name, scale, label, filename in figures:
        values = result.metrics[name] * scale
        values = values[np.isfinite(values)]
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.hist(values, bins=40, color="#3b6ea8", edgecolor="white")
        ax.set_xlabel(label)
        ax.set_ylabel("samples")
        ax.set_title(
            f"{len(values)} samples: mean {values.mean():.4g}, "
            f"5–95 % [{np.percentile(values, 5):.4g}, {np.percentile(values, 95):.4g}]",
            fontsize=9,
        )
        fig.tight_layout()
        fig.savefig(out / filename, dpi=120)
        plt.close(fig)
        print(f"  {out / filename}")


if __name__ == "__main__":
    main()
