"""The reduced stiffness and the time step, chosen, not habit: the sheet-flow validation's θ_max = 1
run (2 mm spheres, a 3D bed 40 layers deep, T = 5 s, two periods, the last measured), with the
preset's contact at half and double its stiffness, and at 10 and 40 steps a contact instead of 20.
Its half-cycle transport and sheet layer are asked to stay within the band a different bed seed
gives (slow: about 15 minutes on 2 cores).

The band: the spread between two bed seeds of the same case, measured in the same test, widened to
25 % of the transport and 2 d of the layer, what `docs/model.md` states."""

from __future__ import annotations

import math

import pytest

from wavebed.bed import make_bed
from wavebed.config import set_value
from wavebed.presets import MATERIAL_CONTACT
from wavebed.run import run_case
from wavebed.studies.validate.cases import sheet_flow_cases
from wavebed.studies.validate.settings import Settings
from wavebed.studies.validate.sheet_flow import measure_sheet_flow

VARIANTS = {
    "preset": {},
    "other seed": {"bed.seed": 2},
    "half stiffness": {"contact.largest_overlap": MATERIAL_CONTACT["largest_overlap"] * math.sqrt(2.0)},
    "double stiffness": {"contact.largest_overlap": MATERIAL_CONTACT["largest_overlap"] / math.sqrt(2.0)},
    "10 steps a contact": {"time.steps_per_contact": 10.0},
    "40 steps a contact": {"time.steps_per_contact": 40.0},
}


def sheet_flow(tmp_path, name: str, keys: dict) -> dict:
    _, runs = sheet_flow_cases(Settings(sheet_shields=(1.0,), grains=("spheres",)))["spheres"]
    case = runs[1.0]
    for key, value in keys.items():
        case = set_value(case, key, value)
    folder = tmp_path / name.replace(" ", "_")
    case = set_value(case, "bed.file", str(folder.with_suffix(".bed.nc")))
    make_bed(case)
    run_case(case, folder)
    return measure_sheet_flow(folder, case, 1.0, "spheres")


@pytest.mark.slow
def test_sheet_flow_transport_is_insensitive_to_the_stiffness_and_the_steps_a_contact(tmp_path):
    rows = {name: sheet_flow(tmp_path, name, keys) for name, keys in VARIANTS.items()}
    for name, row in rows.items():
        print(f"{name}: q+ {row['transport_positive_m2_s']:.3e} q- {row['transport_negative_m2_s']:.3e} layer {row['sheet_layer_d']:.1f} d")
    reference = rows["preset"]
    seed_spread = abs(rows["other seed"]["transport_positive_m2_s"] / reference["transport_positive_m2_s"] - 1.0)
    band = max(0.25, 1.5 * seed_spread)
    for name, row in rows.items():
        assert row["transport_positive_m2_s"] == pytest.approx(reference["transport_positive_m2_s"], rel=band), name
        assert row["sheet_layer_d"] == pytest.approx(reference["sheet_layer_d"], abs=2.0), name
