"""Figures drawn from the model's own laws (matplotlib, labelled with units)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wavebed.physics.drag import equivalent_morison_coefficient, schiller_naumann_cd_numpy


def drag_figure(path: str | Path, law: str = "oda1995", porosities=(0.1, 0.2, 0.3, 0.5, 0.75),
                diameter: float = 2e-3, density: float = 1000.0, viscosity: float = 1e-3):
    """The paper's Fig. 3: the equivalent Morison coefficient C_D* = F/(½ρ(πd²/4)|Δu|²) of one
    grain against Re = ε ρ |Δu| d/μ, one curve per porosity, the single-sphere C_D dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reynolds = np.geomspace(0.1, 1e4, 200)
    figure, axes = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    for eps in porosities:
        axes.loglog(reynolds, equivalent_morison_coefficient(law, reynolds, eps, diameter, density, viscosity), label=f"ε = {eps:g}")
    axes.loglog(reynolds, schiller_naumann_cd_numpy(reynolds), "k:", label="single sphere $C_D$")
    axes.set_xlabel("particle Reynolds number Re = ε ρ |Δu| d / μ [–]")
    axes.set_ylabel("equivalent drag coefficient $C_D^*$ [–]")
    axes.set_title(f"drag law '{law}' (d = {diameter * 1e3:g} mm)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return Path(path)
