"""``ocgp report`` at the command line: what it says about a path that is neither a model
file nor a run directory (issue 21, item 11)."""

from __future__ import annotations

from ocgp.cli import main


def test_a_missing_path_is_called_neither_model_nor_run(tmp_path, capsys) -> None:
    assert main(["report", str(tmp_path / "runs" / "typo")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "does not exist" in err and "model file" in err and "run directory" in err
    assert "ocgp model file" not in err
