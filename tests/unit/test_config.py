import re

import pytest

from wavebed.config import Case, case_from_dict, load_case, set_value
from wavebed.errors import CaseFileError
from wavebed.presets import preset_case, presets, render_case


def test_defaults_are_the_paper_constants():
    case = Case()
    assert case.contact.normal_stiffness == 100.0
    assert case.contact.tangential_stiffness == 25.0
    assert case.contact.normal_damping == 5.0e-3
    assert case.contact.tangential_damping == 2.5e-3
    assert case.contact.friction == pytest.approx(0.57735, rel=1e-5)
    assert case.time.dt == 1e-5
    assert case.grains.number(case.domain.length) == 600


def test_unknown_key_names_the_key_the_value_and_the_allowed_keys(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text("[grains]\ndiamter = 0.002\nlayers = 6\n")
    with pytest.raises(CaseFileError) as error:
        load_case(path)
    text = str(error.value)
    assert "grains.diamter" in text and "0.002" in text
    assert "diameter" in text and "polydispersity" in text


def test_bad_value_names_the_key_and_what_is_allowed(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('[grains]\ndiameter = "2 s"\nlayers = 6\n[contact]\ntangential = "sticky"\n')
    with pytest.raises(CaseFileError) as error:
        load_case(path)
    text = str(error.value)
    assert "grains.diameter = '2 s'" in text and "a length" in text
    assert "contact.tangential = 'sticky'" in text and "history" in text and "frictionless" in text


def test_units_in_case_files_are_converted_to_si(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('[grains]\ndiameter = "2 mm"\ndensity = "2.65 g/cm^3"\nlayers = 6\n[contact]\nnormal_stiffness = "1.0e5 dyn/cm"\n[waves]\nsteepness = "1/60"\n')
    case = load_case(path)
    assert case.grains.diameter == pytest.approx(2e-3)
    assert case.grains.density == pytest.approx(2650.0)
    assert case.contact.normal_stiffness == pytest.approx(100.0)
    assert case.waves.steepness == pytest.approx(1 / 60)


def test_count_and_layers_are_exclusive():
    with pytest.raises(CaseFileError, match="exactly one"):
        case_from_dict({"grains": {"count": 10, "layers": 2}})


def test_invalid_toml_is_reported(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text("[grains\n")
    with pytest.raises(CaseFileError, match="not valid TOML"):
        load_case(path)


@pytest.mark.parametrize("name", presets.names())
def test_every_preset_renders_to_an_annotated_file_that_loads_back_equal(tmp_path, name):
    waves = "waves" in presets[name]
    case = preset_case(name, steepness=1 / 60 if waves else None)
    text = render_case(case, "header")
    assert "[m]" in text and "# Normal spring constant" in text
    path = tmp_path / "case.toml"
    path.write_text(text)
    again = load_case(path)
    assert again.model_dump() == case.model_dump()
    if waves:
        assert again.waves.steepness == pytest.approx(1 / 60)
    else:
        with pytest.raises(CaseFileError, match="not driven by waves"):
            preset_case(name, steepness=1 / 60)


def test_presets_match_the_paper_cases():
    a, b = preset_case("oda1995-a"), preset_case("oda1995-b")
    assert (a.waves.depth, a.waves.period) == (0.05, 2.0)
    assert (b.waves.depth, b.waves.period) == (0.5, 4.0)


def test_unknown_preset_lists_the_known_ones():
    with pytest.raises(KeyError, match="oda1995-a"):
        preset_case("oda2000")


def test_set_value_validates_like_a_file():
    case = set_value(Case(), "waves.steepness", "1/40")
    assert case.waves.steepness == pytest.approx(0.025)
    with pytest.raises(CaseFileError, match="waves.steepness"):
        set_value(Case(), "waves.steepness", "steep")


@pytest.mark.parametrize("contact, message", [
    ({"rolling": "epsd"}, "contact.rolling = 'epsd' is not read by the contact law hooke/viscous/history with rolling 'epsd' at μ_r = 0"),
    ({"rolling_friction": 0.1, "rolling_damping": 0.5}, "contact.rolling_damping = 0.5 is not read by the contact law hooke/viscous/history with rolling 'constant'"),
    ({"rolling_friction": 0.1, "rolling": "elastic"}, "unknown rolling resistance model 'elastic'; known: constant, epsd"),
])
def test_rolling_keys_that_do_nothing_or_name_no_model_are_refused(contact, message):
    from wavebed.errors import CaseFileError

    with pytest.raises(CaseFileError, match=re.escape(message)):
        case_from_dict({"contact": contact}, "test")


@pytest.mark.parametrize("coupling, message", [
    ({"relaxation": 1.5}, "coupling.relaxation = 1.5 is not read by pressure_solver = \"direct\"; it reads: pressure_tolerance"),
    ({"max_pressure_iterations": 50}, "coupling.max_pressure_iterations = 50 is not read by pressure_solver = \"direct\""),
])
def test_sor_keys_under_the_direct_pressure_solve_are_refused(coupling, message):
    with pytest.raises(CaseFileError, match=re.escape(message)):
        case_from_dict({"coupling": coupling}, "test")
    case = case_from_dict({"coupling": {**coupling, "pressure_solver": "sor"}}, "test")
    assert case.coupling.pressure_solver == "sor"


@pytest.mark.parametrize("sections, message", [
    ({"domain": {"periodic_x": False}, "bed": {"tiles": [2, 1]}}, "bed.tiles = [2, 1]: tiles repeat along a periodic x"),
    ({"bed": {"tiles": [1, 2]}}, "bed.tiles = [1, 2]: tiles repeat along y only in a 3D bed periodic in y"),
    ({"bed": {"tiles": [30, 1]}}, "bed.tiles = [30, 1] makes tiles 0.006667 m across, under 4 grain diameters"),
    ({"grains": {"count": 601, "layers": None}, "bed": {"tiles": [2, 1]}}, "grains.count = 601 is not a whole number of grains for each of the 2 tiles"),
])
def test_tiles_that_cannot_repeat_the_bed_are_refused(sections, message):
    with pytest.raises(CaseFileError, match=re.escape(message)):
        case_from_dict(sections, "test")


@pytest.mark.parametrize("sections, message", [
    ({"coupling": {"fluid": "column"}, "column": {"side_wall_friction": "hydroforceengine"}},
     "column.side_wall_friction = 'hydroforceengine': this case has no side walls for it to act on"),
    ({"coupling": {"fluid": "grid"}, "forcing": {"kind": "tunnel"}, "column": {"side_wall_friction": "hydroforceengine"}},
     "column.side_wall_friction = 'hydroforceengine' is not read by the extended grid"),
    ({"coupling": {"fluid": "column"}, "column": {"channel_width": 6.5e-3, "side_wall_friction": "rough"}},
     "unknown side-wall friction law 'rough'; known: hydroforceengine, smooth"),
])
def test_a_side_wall_law_without_side_walls_or_unknown_is_refused(sections, message):
    with pytest.raises(CaseFileError, match=re.escape(message)):
        case_from_dict(sections, "test")
    flume = {"coupling": {"fluid": "column"}, "column": {"channel_width": 6.5e-3, "side_wall_friction": "hydroforceengine"}}
    assert case_from_dict(flume, "test").column.side_wall_friction == "hydroforceengine"
    flume_3d = {"domain": {"width": 6.5e-3, "periodic_y": False}, "coupling": {"fluid": "column"}, "column": {"side_wall_friction": "hydroforceengine"}}
    assert case_from_dict(flume_3d, "test").column.side_wall_friction == "hydroforceengine"
