"""A gain study: ch4's ρ (the finite-time exponent) × γ rate on the figure-eight, each cell
one native run (GIL released, so the grid runs on every core from threads), drawn as a heat
map of the steady tracking error.

    python examples/gain_study.py [out.png]
"""

import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import wmr

ROOT = Path(__file__).resolve().parents[1]
RHO = [0.3, 0.5, 0.7, 0.9]
GAMMA_RATE = [0.5, 1.0, 2.0, 4.0]


def grid(scenario: Path = ROOT / "scenarios" / "figure-eight.toml") -> np.ndarray:
    table = wmr.load_scenario(scenario)
    cells = [(i, j) for i in range(len(RHO)) for j in range(len(GAMMA_RATE))]

    def one(cell):
        i, j = cell
        r = wmr.simulate(table, "ch4", overrides={"laws.ch4.rho": RHO[i],
                                                  "laws.ch4.gamma_rate": GAMMA_RATE[j]})
        return r.figures.get("ss_max_norm_e_m", np.nan) if r.status == "completed" else np.nan

    with ThreadPoolExecutor() as pool:
        values = list(pool.map(one, cells))
    return np.array(values, dtype=float).reshape(len(RHO), len(GAMMA_RATE))


def draw(e: np.ndarray, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    im = ax.imshow(e * 1000, origin="lower", cmap="viridis")
    ax.set_xticks(range(len(GAMMA_RATE)), [str(g) for g in GAMMA_RATE])
    ax.set_yticks(range(len(RHO)), [str(r) for r in RHO])
    ax.set_xlabel("laws.ch4.gamma_rate")
    ax.set_ylabel("laws.ch4.rho")
    for (i, j), v in np.ndenumerate(e * 1000):
        ax.text(j, i, f"{v:.2f}", ha="center", va="center", color="w", fontsize=8)
    fig.colorbar(im, label="steady max‖e‖ [mm]")
    ax.set_title("ch4 on the figure-eight")
    fig.tight_layout()
    fig.savefig(png, dpi=80)
    plt.close(fig)


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "out/gain-study.png")
    target.parent.mkdir(parents=True, exist_ok=True)
    e = grid()
    draw(e, target)
    print(f"wrote {target}; best steady max‖e‖ {np.nanmin(e) * 1000:.2f} mm")
