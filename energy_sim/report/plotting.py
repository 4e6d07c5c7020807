"""PNG figures (matplotlib, imported lazily with the Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def plot_energy_curves(results: dict[str, Any], xlabel: str, title: str, path: Path) -> None:
    """One curve per profile kind: closed form (line), simulation (dots), optimum (star)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    for kind, res in results.items():
        if res.closed is not None:
            (line,) = ax.plot(res.curve.x, res.curve.closed_J, "-", label=f"{kind}, closed form")
            color, style = line.get_color(), "o"
        else:
            color, style = None, "s-"
        (pts,) = ax.plot(
            res.curve.x,
            res.curve.sim_J,
            style,
            ms=3,
            color=color,
            label=f"{kind}, MuJoCo simulation",
        )
        line = pts
        ax.plot(
            [res.sim.x],
            [res.sim.E_J],
            "*",
            ms=14,
            color=line.get_color(),
            mec="k",
            label=f"{kind} optimum: {res.sim.x:.3g}, {res.sim.E_J:.1f} J",
        )
    ax.set_xlabel(xlabel)
    ax.set_ylabel("energy per round trip [J]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
