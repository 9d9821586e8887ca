"""The validation's report: report.md, its sections in order, and its figures."""

from __future__ import annotations

from pathlib import Path

from wavebed.analysis import figures
from wavebed.physics import thresholds
from wavebed.studies.validate.flume import flume_section
from wavebed.studies.validate.onset import ONSET_SHARE, case_a_section, onset_section
from wavebed.studies.validate.sheet_flow import sheet_flow_section


QUICK_NOTE = [
    "**A check of the machinery, not a validation** (`wavebed validate --quick`): beds of 16 layers and 4 cm, plane grains,",
    "a sheet-flow period of 1 s, three tunnel velocities, two seconds of Frey's flume (experiment 6 alone). Every case runs",
    "end to end, but these runs are too small and short to compare with the experiments, and no verdict is drawn.",
    "`wavebed validate` runs the validation (see the README for how long it takes).",
    "",
]


def write_report(output: Path, rows: list[dict], flumes: list[dict], sheet: list[dict], *, quick: bool = False) -> Path:
    """report.md and its figures, from the validation's rows, the flume's runs (one per experiment) and the sheet-flow rows;
    ``quick``: the report of ``--quick``, which says what it is and draws no verdict."""
    figures_dir = output / "figures"
    figures_dir.mkdir(exist_ok=True)
    tunnel = [r for r in rows if r["kind"] == "tunnel"]
    paper = [r for r in rows if r["kind"] == "case_a"]
    critical = thresholds.soulsby_whitehouse_critical_shields(2.0e-3, 2.65)
    lines = [
        "# wavebed validation: the water column" + (" (quick check of the machinery)" if quick else ""),
        "",
        *(QUICK_NOTE if quick else []),
        f"Surface grains: the mobile grains within 1 d of the highest; a run *moves* when at least {ONSET_SHARE:.0%} of them",
        "leave their pockets (move more than d/2) in the last period. θ: ½ f_w U₁²/((s − 1) g d), Swart's f_w at",
        "k_s = 2.5 d; θ_sim: the column's peak shear stress at the bed surface over the last period, as a Shields number.",
        "",
        *onset_section(tunnel, critical, verdicts=not quick),
        *case_a_section(paper),
    ]
    figures.onset_figure(figures_dir / "onset.png", tunnel, paper, critical, ONSET_SHARE)
    lines += ["", "![onset](figures/onset.png)", ""]
    lines += flume_section(flumes, figures_dir, verdicts=not quick)
    lines += sheet_flow_section(sheet, figures_dir, verdicts=not quick)
    report = output / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
