"""Hostile files: devices, FIFOs, directories, files over their cap and text nested thousands
of levels deep are each one line naming the file (``ocgp.io.limits``), never a hang, a
``MemoryError`` or a ``RecursionError``; and an ``.npz`` loader decompresses only the arrays it
uses, within a total cap, checked before anything is decompressed."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from cli_runner import run
from file_damage import assert_refused
from ocgp.errors import ConfigError, InvalidInputError, LogFormatError
from ocgp.gp import RBF, OnlineGP
from ocgp.io import limits, npz
from ocgp.io.config_source import parse_override, read_toml
from ocgp.io.status import read_status
from ocgp.io.steplog import read_records
from ocgp.robotlog import read_log
from ocgp.robotlog.size import peek_rows

DEEP = 3000


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.csv"
    os.mkfifo(path)
    return path


def one_line(exc: pytest.ExceptionInfo[BaseException]) -> str:
    message = str(exc.value)
    assert len(message.splitlines()) == 1, message
    return message


# ------------------------------------------------------------------ non-regular and large
@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_device_as_config_is_refused_without_reading(device):
    with pytest.raises(ConfigError) as exc:
        read_toml(device)
    assert f"{device} is a character device, not a regular file" in one_line(exc)


def test_a_fifo_is_refused_without_waiting_for_a_writer(fifo):
    with pytest.raises(ConfigError) as exc:
        read_toml(fifo)
    assert "is a FIFO (named pipe)" in one_line(exc)
    with pytest.raises(LogFormatError) as exc:
        read_log(fifo)
    assert "is a FIFO" in one_line(exc)
    assert peek_rows(fifo) is None  # the fit's size check does not hang either


def test_a_device_as_log_is_refused(tmp_path):
    link = tmp_path / "zero.csv"
    link.symlink_to("/dev/zero")
    assert_refused(lambda: read_log(link), link, "is a character device", error=LogFormatError)
    npz_link = tmp_path / "zero.npz"
    npz_link.symlink_to("/dev/zero")
    assert_refused(lambda: read_log(npz_link), npz_link, "is a character device",
                   error=LogFormatError)


def test_a_config_over_its_cap_is_refused_by_size(tmp_path):
    big = tmp_path / "big.toml"
    with open(big, "wb") as fh:  # sparse: no disk used
        fh.truncate(limits.CONFIG_BYTES + 1)
    with pytest.raises(ConfigError) as exc:
        read_toml(big)
    assert "is 4 MiB, over the limit of 4 MiB for config files" in one_line(exc)


def test_read_bytes_never_reads_past_its_cap(tmp_path):
    path = tmp_path / "f.json"
    path.write_bytes(b"x" * 100)
    assert limits.read_bytes(path, "file", 100) == b"x" * 100
    with pytest.raises(InvalidInputError, match="over the limit of 99 bytes"):
        limits.read_bytes(path, "file", 99)


def test_the_cli_refuses_dev_zero_as_config_in_one_line(capsys):
    code, _, err = run(["experiment", "plan", "--config", "/dev/zero"], capsys)
    assert code == 2 and err.count("\n") == 1 and "character device" in err, err


def test_a_byte_order_mark_in_a_config_is_skipped(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbfseed = 3\n")
    assert read_toml(path) == {"seed": 3}


# -------------------------------------------------------------------------- deep nesting
@pytest.mark.parametrize("value", ["[" * DEEP + "]" * DEEP,
                                   "{a = " * 500 + "1" + "}" * 500,
                                   "[" * 100 + "]" * 100])
def test_a_deeply_nested_config_is_one_config_error(tmp_path, value):
    path = tmp_path / "deep.toml"
    path.write_text(f"seed = {value}\n")
    with pytest.raises(ConfigError) as exc:
        read_toml(path)
    message = one_line(exc)
    assert str(path) in message and "levels deep" in message, message


def test_a_deeply_nested_override_is_one_config_error():
    with pytest.raises(ConfigError) as exc:
        parse_override("seed=" + "[" * DEEP + "]" * DEEP)
    assert f"--set: key 'seed': nested {DEEP:,} levels deep" in one_line(exc)


def test_plan_sweep_resume_on_a_deep_config_toml_is_one_line(tmp_path, capsys):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "config.toml").write_text("seeds = " + "[" * DEEP + "]" * DEEP + "\n")
    code, _, err = run(["experiment", "plan-sweep", "--out", out, "--resume"], capsys)
    assert code == 2 and err.count("\n") == 1 and "levels deep" in err, err


def deep_json(depth: int = DEEP) -> str:
    return '{"state": "complete", "x": ' + "[" * depth + "]" * depth + "}"


def test_deep_json_in_status_steps_and_metrics_is_one_line(tmp_path, capsys):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "status.json").write_text(deep_json())
    with pytest.raises(InvalidInputError) as exc:
        read_status(run_dir)
    assert "status.json: nested" in one_line(exc)
    code, _, err = run(["report", run_dir], capsys)
    assert code == 2 and err.count("\n") == 1 and "levels deep" in err, err
    steps = run_dir / "steps.jsonl"
    steps.write_text('{"t": 0}\n' + deep_json() + "\n")
    with pytest.raises(InvalidInputError) as exc:
        read_records(steps)
    assert "steps.jsonl, line 2: nested" in one_line(exc)
    code, _, err = run(["export-log", run_dir, "--out", tmp_path / "log.csv"], capsys)
    assert code == 2 and err.count("\n") == 1 and "levels deep" in err, err
    metrics = run_dir / "metrics.json"
    metrics.write_text(deep_json(80))
    with pytest.raises(InvalidInputError, match="nested more than 64 levels"):
        limits.read_json(metrics, "metrics file")


def test_text_depth_skips_strings():
    assert limits.text_depth('["[[[", {"a": "]]"}]') == 2
    assert json.loads(json.dumps([[[1]]])) == [[[1]]]
    assert limits.text_depth("[[[1]]]") == 3


# ---------------------------------------------------------------- npz: only what is used
@pytest.fixture
def gp_file(tmp_path):
    gp = OnlineGP(RBF(0.3), noise_variance=1e-2)
    rng = np.random.default_rng(0)
    gp.add(rng.normal(size=(10, 2)), rng.normal(size=10))
    path = tmp_path / "gp.npz"
    gp.save(path)
    return gp, path


def with_arrays(path: Path, out: Path, **extra: np.ndarray) -> Path:
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(extra)
    np.savez_compressed(out, **arrays)
    return out


def decompressed(monkeypatch) -> list[str]:
    """The keys read_member decompresses from now on."""
    seen: list[str] = []
    real = npz._read_member

    def spy(archive, info, path, key, remedy, error):
        seen.append(key)
        return real(archive, info, path, key, remedy, error)

    monkeypatch.setattr(npz, "_read_member", spy)
    return seen


def test_an_unused_array_is_never_decompressed(gp_file, tmp_path, monkeypatch):
    gp, path = gp_file
    bloated = with_arrays(path, tmp_path / "bloated.npz", junk=np.zeros(4_000_000))
    seen = decompressed(monkeypatch)
    loaded = OnlineGP.load(bloated)
    assert loaded.n == gp.n and "junk" not in seen and "X" in seen


def test_a_huge_needed_array_is_refused_from_its_header(gp_file, tmp_path, monkeypatch):
    _, path = gp_file
    bad = with_arrays(path, tmp_path / "bad.npz", packed=np.zeros(3_000_000))
    seen = decompressed(monkeypatch)
    assert_refused(lambda: OnlineGP.load(bad), bad, "array 'packed' has shape (3000000,)")
    assert "packed" not in seen
    seen.clear()
    many = with_arrays(path, tmp_path / "many.npz", X=np.zeros((30_000, 2)))
    assert_refused(lambda: OnlineGP.load(many), many, "holds a GP of 30,000 points")
    assert "X" not in seen


def test_the_total_cap_counts_every_array_read(gp_file, monkeypatch):
    _, path = gp_file
    monkeypatch.setattr(npz, "MAX_TOTAL_BYTES", 500)
    assert_refused(lambda: OnlineGP.load(path), path, "ocgp reads at most 500 bytes from one file")


def test_an_npz_from_a_fifo_is_refused(tmp_path):
    pipe = tmp_path / "m.npz"
    os.mkfifo(pipe)
    assert_refused(lambda: npz.open_npz(pipe, "an ocgp model file", "fit again"), pipe,
                   "is a FIFO")


def test_a_fifo_config_toml_in_a_run_does_not_hang_its_report(tmp_path, capsys):
    import signal

    from ocgp.io.rundir import RunDir

    with RunDir(tmp_path / "run") as rd:
        rd.write_text("config.toml", "seed = 0\n")
    (tmp_path / "run" / "config.toml").unlink()
    os.mkfifo(tmp_path / "run" / "config.toml")

    def hung(signum, frame):
        raise TimeoutError("ocgp report waited on a FIFO")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.alarm(30)
    try:
        code, out, err = run(["report", tmp_path / "run"], capsys)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert code == 0, err
    assert (tmp_path / "run" / "report.html").is_file()


def test_a_status_json_past_its_small_cap_is_one_line(tmp_path):
    """A run's status.json is under a kB; a 2 MiB one (64 MiB of ``{}`` parsed into 3.2 GB)
    is refused before it is parsed."""
    from ocgp.io.limits import STATUS_BYTES

    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "status.json").write_text("[" + "{}," * (STATUS_BYTES // 3 + 10) + "{}]")
    with pytest.raises(InvalidInputError, match="over the limit of 1 MiB") as caught:
        read_status(run_dir)
    assert "\n" not in str(caught.value)
