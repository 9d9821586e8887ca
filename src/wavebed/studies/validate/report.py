"""The validation's report: report.md, its sections in order, and its figures."""

from __future__ import annotations

from pathlib import Path

from wavebed.analysis import figures
from wavebed.physics import thresholds
from wavebed.studies.validate.flume import flume_section
from wavebed.studies.validate.onset import ONSET_SHARE, case_a_section, onset_section
from wavebed.studies.validate.sheet_flow import sheet_flow_section


def write_report(output: Path, rows: list[dict], flume: dict, sheet: list[dict]) -> Path:
    """report.md and its figures, from the validation's rows, the flume's profiles and the sheet-flow rows."""
    figures_dir = output / "figures"
    figures_dir.mkdir(exist_ok=True)
    tunnel = [r for r in rows if r["kind"] == "tunnel"]
    paper = [r for r in rows if r["kind"] == "case_a"]
    critical = thresholds.soulsby_whitehouse_critical_shields(2.0e-3, 2.65)
    lines = [
        "# wavebed validation: the water column",
        "",
        f"Surface grains: the mobile grains within 1 d of the highest; a run *moves* when at least {ONSET_SHARE:.0%} of them",
        "leave their pockets (move more than d/2) in the last period. θ: ½ f_w U₁²/((s − 1) g d), Swart's f_w at",
        "k_s = 2.5 d; θ_sim: the column's peak shear stress at the bed surface over the last period, as a Shields number.",
        "",
        *onset_section(tunnel, critical),
        *case_a_section(paper),
    ]
    figures.onset_figure(figures_dir / "onset.png", tunnel, paper, critical, ONSET_SHARE)
    lines += ["", "![onset](figures/onset.png)", ""]
    lines += flume_section(flume, figures_dir)
    lines += sheet_flow_section(sheet, figures_dir)
    report = output / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
