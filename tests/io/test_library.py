"""The model library's store: round trip, checksums, refusals in one line, atomic writes under
a kill, and two writers at once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.io.library import MARKER, LibraryError, ModelLibrary, check_key


def _arrays(seed: int, n: int = 5) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {"X": rng.normal(size=(n, 2)), "y": rng.normal(size=n), "features": np.array("xy")}


def test_round_trip_sorted_and_idempotent(tmp_path: Path) -> None:
    lib = ModelLibrary(tmp_path / "lib")
    a = lib.add("cylinder-r40-h200", _arrays(0), {"scene": "crowded/0", "object": 3})
    b = lib.add("cylinder-r40-h200", _arrays(1), {"scene": "crowded/0", "object": 4})
    lib.add("box-40x60x200", _arrays(2), {})
    assert lib.add("cylinder-r40-h200", _arrays(0), {"scene": "crowded/0", "object": 3}) == a
    assert lib.keys() == ["box-40x60x200", "cylinder-r40-h200"]
    entries = lib.entries("cylinder-r40-h200")
    assert [e.path for e in entries] == sorted([a, b])
    got = {e.meta["object"]: e for e in entries}
    np.testing.assert_array_equal(got[3].arrays["X"], _arrays(0)["X"])
    assert str(got[4].arrays["features"]) == "xy"
    assert set(got[3].arrays) == {"X", "y", "features"}
    again = ModelLibrary(tmp_path / "lib")  # an existing library opens as it is
    assert len(again.entries()) == 3 and again.count("box-40x60x200") == 1


def test_refuses_a_directory_that_is_not_a_library(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(LibraryError, match="not an ocgp model library"):
        ModelLibrary(tmp_path)
    (tmp_path / "notes.txt").unlink()
    (tmp_path / MARKER).write_text('{"format": "something else"}')
    with pytest.raises(LibraryError, match="expected"):
        ModelLibrary(tmp_path)


@pytest.mark.parametrize("key", ["", "Cylinder", "a/b", "1abc", "x" * 81, None])
def test_bad_keys(key: object) -> None:
    with pytest.raises(InvalidInputError, match="library key"):
        check_key(key)


def _one_line(exc: pytest.ExceptionInfo[BaseException]) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_corrupt_entry_is_refused_in_one_line_naming_it(tmp_path: Path) -> None:
    lib = ModelLibrary(tmp_path)
    path = lib.add("cylinder-r40-h200", _arrays(0, 200), {})
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF  # damage inside the compressed arrays
    path.write_bytes(bytes(data))
    with pytest.raises(LibraryError) as exc:
        lib.entries()
    assert str(path) in _one_line(exc)
    path.write_bytes(bytes(data[: len(data) // 3]))  # cut short
    with pytest.raises(LibraryError) as exc:
        lib.entries()
    assert str(path) in _one_line(exc)


def test_altered_entry_fails_its_checksum(tmp_path: Path) -> None:
    from ocgp.io.atomic import write_npz
    from ocgp.io.npz import read_npz

    lib = ModelLibrary(tmp_path)
    path = lib.add("cylinder-r40-h200", _arrays(0), {})
    data = read_npz(path, "an entry", "")
    data["y"] = data["y"] + 1e-12  # a valid archive whose numbers changed
    with path.open("wb") as fh:
        write_npz(fh, data)
    with pytest.raises(LibraryError, match="checksum") as exc:
        lib.entries()
    assert str(path) in _one_line(exc)


_WRITER = """
import sys, numpy as np
from ocgp.io.library import ModelLibrary
lib = ModelLibrary(sys.argv[1])
rng = np.random.default_rng(int(sys.argv[2]))
for i in range(int(sys.argv[3])):
    lib.add("cylinder-r40-h200", {"X": rng.normal(size=(int(sys.argv[4]), 2))}, {"i": i})
print("done", flush=True)
"""


def test_survives_a_kill_mid_write(tmp_path: Path) -> None:
    lib = ModelLibrary(tmp_path)
    kept = lib.add("cylinder-r40-h200", _arrays(0), {"before": True})
    # a writer of large entries (tens of MB each), killed while its temporary file grows
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(tmp_path), "1", "50",
                             "3000000"], stdout=subprocess.PIPE)
    folder = tmp_path / "cylinder-r40-h200"
    deadline = time.monotonic() + 60
    while not any(p.name.startswith(".") for p in folder.iterdir()):
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    entries = ModelLibrary(tmp_path).entries()  # the half-written file is never read
    assert kept in [e.path for e in entries]
    assert all(e.meta == {"before": True} or "i" in e.meta for e in entries)
    assert any(p.name.endswith(".tmp") for p in folder.iterdir())  # it was cut mid-write


def test_two_writers_at_once(tmp_path: Path) -> None:
    ModelLibrary(tmp_path)
    procs = [subprocess.Popen([sys.executable, "-c", _WRITER, str(tmp_path), str(seed), "20",
                               "50"], stdout=subprocess.PIPE) for seed in (1, 2)]
    for proc in procs:
        assert proc.communicate(timeout=120)[0].strip() == b"done"
    entries = ModelLibrary(tmp_path).entries()
    assert len(entries) == 40


_OPENER = """
import sys
from ocgp.io.library import ModelLibrary
for i in range(100):  # both processes race to create each of 100 new libraries
    ModelLibrary(f"{sys.argv[1]}/lib{i}")
print("done", flush=True)
"""


def test_two_runs_create_one_library_at_once(tmp_path: Path) -> None:
    procs = [subprocess.Popen([sys.executable, "-c", _OPENER, str(tmp_path)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    for proc in procs:
        out, err = proc.communicate(timeout=120)
        assert out.strip() == b"done", err.decode()
    assert all((tmp_path / f"lib{i}" / MARKER).is_file() for i in range(100))
