"""A robustness campaign on a Dask LocalCluster, drawn with matplotlib: one histogram of each
claim condition's ratio over the samples (with its bound), and each law's CDF of the steady
tracking error. The same code is the notebook campaign.ipynb.

    python examples/campaign.py [samples] [out.png]
"""

import os
import sys
from pathlib import Path
from typing import Dict

import numpy as np
import pandas as pd

import wmr
import wmr.campaign

ROOT = Path(__file__).resolve().parents[1]

#: The figures each claim quantity is the larger of (src/sim/claims.rs, `Quantity`).
QUANTITY_FIGURES = {
    "ss_max_norm_e": ["figures.ss_max_norm_e_m"],
    "peak_tau": ["figures.peak_demand_r_nm", "figures.peak_demand_l_nm"],
    "ss_max_abs_s": ["figures.ss_max_abs_s1_rad_s", "figures.ss_max_abs_s2_rad_s"],
    "ss_tv_tau": ["figures.ss_tv_tau_nm"],
}


def claim_ratios(df: pd.DataFrame, summary: Dict) -> Dict[str, np.ndarray]:
    """Per claim condition ("ch2/ch3 ss_max_norm_e"), its ratio on every sample where both
    laws completed."""
    done = df[df["status"] == "completed"]
    out = {}
    for claim in summary["claims"]:
        for condition in claim["conditions"]:
            laws, quantity = condition["key"].split(" ")
            a, b = laws.split("/")
            value = done[QUANTITY_FIGURES[quantity]].max(axis=1)
            by_law = pd.DataFrame({"sample": done["sample"], "law": done["law"], "v": value})
            table = by_law.pivot(index="sample", columns="law", values="v")
            if a in table and b in table:
                ratio = (table[a] / table[b]).dropna()
                out[condition["key"]] = ratio.to_numpy()
    return out


def draw(df: pd.DataFrame, summary: Dict, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    ratios = claim_ratios(df, summary)
    conditions = [c for claim in summary["claims"] for c in claim["conditions"]]
    fig, axes = plt.subplots(3, 3, figsize=(13, 10))
    for ax, condition in zip(axes.flat, conditions):
        r = ratios.get(condition["key"], np.array([]))
        r = r[np.isfinite(r) & (r > 0)]
        if len(r):
            ax.hist(r, bins=np.geomspace(r.min(), r.max() * 1.0001, 20))
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.axvline(condition["threshold"], color="k", linestyle="--")
        ax.set_title(f"{condition['ratio']} {condition['bound']}\nholds {condition['holds_fraction']:.0%}",
                     fontsize=9)
    ax = axes.flat[-1]
    for law in wmr.LAWS:
        e = np.sort(df[(df["law"] == law) & (df["status"] == "completed")]["figures.ss_max_norm_e_m"].to_numpy())
        if len(e):
            ax.step(e, np.arange(1, len(e) + 1) / len(e), where="post", label=law)
    ax.set_xscale("log")
    ax.set_xlabel("steady max‖e‖ [m]")
    ax.set_title("per-law CDF", fontsize=9)
    ax.legend(fontsize=8)
    fig.suptitle(f"{summary['campaign']}: {summary['samples']} samples, seed {summary['seed']}")
    fig.tight_layout()
    fig.savefig(png, dpi=80)
    plt.close(fig)


def main(samples: int, png: Path) -> Dict:
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        df = wmr.campaign.run(ROOT / "campaigns" / "robustness.toml", samples=samples, seed=1,
                              client=client)
    summary = wmr.campaign.summary(df)
    draw(df, summary, png)
    return summary


if __name__ == "__main__":  # the workers are spawned processes: they import this file
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    target = Path(sys.argv[2] if len(sys.argv) > 2 else "out/campaign.png")
    target.parent.mkdir(parents=True, exist_ok=True)
    s = main(n, target)
    print(f"wrote {target}: all six claims hold on {s['all_claims_hold_fraction']:.0%} of {n} samples")
