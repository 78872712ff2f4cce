"""Meta-tests: the documentation lists every scenario key; every example runs headless."""

import os
import pathlib
import re
import subprocess
import sys

import pytest

import uwsnake.experiments  # noqa: F401  (registers every key)
from uwsnake.experiments.schema import SCHEMA, schema_markdown

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_scenario_keys_doc_is_up_to_date():
    text = (ROOT / "docs" / "scenarios.md").read_text()
    block = re.search(r"<!-- BEGIN KEYS -->\n(.*)<!-- END KEYS -->", text, re.S)
    assert block, "docs/scenarios.md lost its key markers"
    assert block.group(1) == schema_markdown(), "run `python -m uwsnake.experiments.docs` to update"


def test_every_key_has_unit_and_doc():
    for path, key in SCHEMA.items():
        assert key.unit and key.doc, path


EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.name for e in EXAMPLES])
def test_example_runs_headless(example, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, str(example)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
