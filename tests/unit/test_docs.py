from pathlib import Path

from wavebed.reference import case_file_reference

DOCS = Path(__file__).parents[2] / "docs"


def test_case_file_reference_is_current():
    # regenerate with: python -m wavebed.reference > docs/case-file.md
    assert (DOCS / "case-file.md").read_text() == case_file_reference()


def test_every_case_key_is_documented():
    from wavebed.config import Case

    text = (DOCS / "case-file.md").read_text()
    for section, field in Case.model_fields.items():
        assert f"`{section}`" in text or f"[{section}]" in text
