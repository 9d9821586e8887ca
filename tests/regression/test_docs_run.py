"""The README and every tutorial, run as written: each document's shell and Python blocks, in
order, in one fresh folder (the repository's examples beside it, as in a clone).

A block runs exactly as printed. The line before its fence may carry a marker,
``<!-- docs-test: NAME=VALUE ... -->``, that sets environment variables for it: the only one
used is ``WAVEBED_SHORT_RUN`` (``wavebed.short_run``), which cuts every run and every bed's
settling to a few simulated seconds and says so. Two things are not run, and are checked
instead: a ``pip install`` step (the package is installed in this environment already, by
CI's first command; the extras it names must exist), and the block of the README that is CI's
own test command (``<!-- docs-test: ci -->``; ``.ci/run`` runs exactly it, checked below).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]
DOCUMENTS = ["README.md", "docs/tutorial.md", "docs/tutorial-tunnel.md", "docs/tutorial-3d.md"]
RUNNABLE = {"bash": "bash", "python": "python"}
FENCE = re.compile(r"(?:^<!-- docs-test: (?P<marker>[^>]*) -->\n)?^```(?P<language>\w*)\n(?P<body>.*?)^```\n", re.S | re.M)
INSTALL = re.compile(r"^(?:python -m )?pip install (?P<what>\S+)\s*(?:&&\s*)?")


def blocks(document: str) -> list[tuple[str, str, str]]:
    """(language, marker, text) of every fenced block of ``document``, in order."""
    text = (ROOT / document).read_text()
    return [(m["language"], (m["marker"] or "").strip(), m["body"]) for m in FENCE.finditer(text)]


def _extras() -> set[str]:
    return set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])


def _without_install(line: str) -> str:
    """A command line less its leading ``pip install X &&`` step, whose extras are checked."""
    match = INSTALL.match(line)
    if not match:
        return line
    what = match["what"].strip("'\"")
    assert what == "." or (what.startswith(".[") and set(what[2:-1].split(",")) <= _extras()), f"{line!r} installs an unknown extra"
    return line[match.end():]


def _environment(marker: str) -> dict[str, str]:
    variables = dict(os.environ, MPLBACKEND="Agg")
    for setting in marker.split():
        name, _, value = setting.partition("=")
        assert name == "WAVEBED_SHORT_RUN" and value, f"unknown docs-test marker {setting!r}"
        variables[name] = value
    return variables


def run_document(document: str, folder: Path) -> None:
    shutil.copytree(ROOT / "examples", folder / "examples")
    for number, (language, marker, text) in enumerate(blocks(document)):
        if language not in RUNNABLE or marker == "ci":
            continue
        if language == "bash":
            script = "\n".join(_without_install(line) for line in text.splitlines())
            command = ["bash", "-euo", "pipefail", "-c", script]
        else:
            command = [sys.executable, "-c", text]
        done = subprocess.run(command, cwd=folder, env=_environment(marker), capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"{document}, block {number + 1} ({language}):\n{text}\nstdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}"
        assert "Traceback" not in done.stderr, f"{document}, block {number + 1}: {done.stderr[-3000:]}"


@pytest.mark.parametrize("document", DOCUMENTS)
def test_the_document_runs_as_written(document, tmp_path):
    run_document(document, tmp_path)


def test_the_readme_s_test_command_is_what_ci_runs():
    (ci_block,) = [text for _, marker, text in blocks("README.md") if marker == "ci"]
    command = [line for line in ci_block.splitlines() if line and not line.startswith("#")]
    assert len(command) == 1 and command[0] in (ROOT / ".ci" / "run").read_text()


def test_every_block_is_run_or_shown():
    """A block is a shell or Python one the test runs, or one that is only shown (a case file's
    keys in TOML, a folder tree): no block goes unrun for want of a language tag."""
    for document in DOCUMENTS:
        for language, marker, text in blocks(document):
            assert language in (*RUNNABLE, "toml", "text"), f"{document}: a block without a known language:\n{text}"
            for setting in marker.split() if marker != "ci" else ():
                assert setting.startswith("WAVEBED_SHORT_RUN="), f"{document}: marker {marker!r}"
