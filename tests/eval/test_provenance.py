"""A run folder says which software wrote its records (``software.json``)."""

from __future__ import annotations

import json
import logging

import numpy as np

from eval import provenance
from eval.cli import main
from eval.provenance import SOFTWARE, record_software


def test_a_run_records_the_versions_it_ran_under(tmp_path, short_scenarios):
    out = tmp_path / "run"
    argv = ["--scenario", short_scenarios[0], "--workers", "1", "--out", str(out)]
    assert main(argv + ["--no-figures", "--no-progress"]) == 0
    (entry,) = json.loads((out / SOFTWARE).read_text())
    assert entry["packages"]["numpy"] == np.__version__
    assert entry["packages"]["pybullet"] is not None
    assert entry["cpu"]
    assert main(argv + ["--no-figures", "--no-progress"]) == 0  # a resume under the same
    assert len(json.loads((out / SOFTWARE).read_text())) == 1  # software adds nothing


def test_a_resume_under_other_software_is_added_and_warned(tmp_path, monkeypatch, caplog):
    record_software(tmp_path)
    here = provenance.software_record()
    other = {**here, "packages": {**here["packages"], "numpy": "0.0-other"}}
    monkeypatch.setattr(provenance, "software_record", lambda: other)
    with caplog.at_level(logging.WARNING, logger="eval.provenance"):
        entries = record_software(tmp_path)
    assert entries == [here, other]
    assert json.loads((tmp_path / SOFTWARE).read_text()) == [here, other]
    assert "numpy 0.0-other" in caplog.text


def test_a_damaged_file_is_replaced(tmp_path, caplog):
    (tmp_path / SOFTWARE).write_text("[{not json")
    with caplog.at_level(logging.WARNING, logger="eval.provenance"):
        (entry,) = record_software(tmp_path)
    assert "damaged" in caplog.text
    assert entry == provenance.software_record()
