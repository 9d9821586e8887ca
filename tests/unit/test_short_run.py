"""WAVEBED_SHORT_RUN: runs and settling cut short, each cut said; a bad value is one line."""

import warnings

import pytest

from conftest import small_case
from wavebed.errors import CaseFileError
from wavebed.short_run import ShortRunWarning, shortened, short_run_time


@pytest.mark.parametrize("value", ["abc", "-1", "0", "inf", "nan"])
def test_a_bad_value_is_one_line_naming_the_variable(monkeypatch, value):
    monkeypatch.setenv("WAVEBED_SHORT_RUN", value)
    with pytest.raises(CaseFileError, match=r"^WAVEBED_SHORT_RUN = .*allowed a positive number of seconds") as error:
        short_run_time()
    assert "\n" not in str(error.value)


def test_unset_or_longer_changes_nothing_and_a_cut_is_said(monkeypatch):
    monkeypatch.delenv("WAVEBED_SHORT_RUN", raising=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert shortened(5.0, "the run") == 5.0
        monkeypatch.setenv("WAVEBED_SHORT_RUN", "10")
        assert shortened(5.0, "the run") == 5.0
    monkeypatch.setenv("WAVEBED_SHORT_RUN", "0.25")
    with pytest.warns(ShortRunWarning, match="the run stops at 0.25 s of its 5 s"):
        assert shortened(5.0, "the run") == 0.25


def test_a_bed_cut_short_is_kept_unsettled_with_a_warning(tmp_path, monkeypatch):
    from wavebed.bed import initial_grains, settle

    case = small_case(tmp_path)
    monkeypatch.setenv("WAVEBED_SHORT_RUN", "0.002")
    with pytest.warns(ShortRunWarning) as said:
        result = settle(case, initial_grains(case))
    assert result.time == pytest.approx(0.002, abs=case.bed.check_interval)
    assert any("kept unsettled" in str(w.message) for w in said)
    monkeypatch.delenv("WAVEBED_SHORT_RUN")
    with pytest.raises(Exception, match="did not settle"):
        settle(case.model_copy(update={"bed": case.bed.model_copy(update={"max_settling_time": 0.002, "check_interval": 0.001})}),
               initial_grains(case))
