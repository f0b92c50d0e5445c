"""Fuzzing every loader with random and hostile files: each must give a correct result or one
ocgp error (an :class:`~ocgp.errors.OcgpError`, its message one line), never a traceback, a
hang or an allocation without bound.

Each test runs its loader under a limit on the process's address space (``RLIMIT_AS``: what
it had when the test began plus :data:`HEADROOM`), so an unbounded allocation fails as a
``MemoryError``, and under an alarm of :data:`SECONDS` (a hang fails as ``TimeoutError``);
both are restored after the test. Examples are few and bounded (``max_examples``), so the
whole suite takes seconds.
"""

from __future__ import annotations

import io
import json
import os
import resource
import signal
import warnings
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ocgp.errors import OcgpError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.gp import RBF, OnlineGP
from ocgp.io.config_source import parse_override, read_toml
from ocgp.io.limits import read_json
from ocgp.io.npz import read_npz
from ocgp.io.status import read_status
from ocgp.io.steplog import read_records, read_steps
from ocgp.models import MultiObjectModel
from ocgp.robotlog import RobotLog, load_model_file, read_log, save_model, write_log
from ocgp.robotlog.rosbag import read_bag

HEADROOM = 1536 * 2**20
"""Address space a loader may take beyond what the test process had (1.5 GiB)."""
SECONDS = 60
"""Longest one fuzz test may run before it counts as hung."""

FUZZ = settings(max_examples=40, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


def _address_space() -> int:
    with open("/proc/self/statm", encoding="ascii") as fh:
        return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")


@pytest.fixture(autouse=True)
def bounded() -> Iterator[None]:
    """The test under a memory limit and an alarm, both lifted afterwards."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = _address_space() + HEADROOM
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)

    def hung(signum: int, frame: Any) -> None:
        raise TimeoutError(f"a loader ran for more than {SECONDS} s")

    previous = signal.signal(signal.SIGALRM, hung)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    signal.alarm(SECONDS)
    try:
        yield
    finally:
        signal.alarm(0)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        signal.signal(signal.SIGALRM, previous)


def outcome(load: Callable[[], Any]) -> Any:
    """``load()``'s result, or None when it raised an OcgpError of one line; anything else
    (a traceback of another kind, MemoryError, RecursionError, TimeoutError) fails the test."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # repair and unit warnings are fine
            return load()
    except OcgpError as exc:
        message = str(exc)
        assert message and "\n" not in message, repr(message)
        return None


def _hostile_nesting(draw: st.DrawFn, opener: str, closer: str) -> str:
    depth = draw(st.sampled_from([1, 5, 63, 64, 65, 200, 999, 1000, 5000, 20000]))
    return opener * depth + closer * draw(st.sampled_from([0, depth]))


@st.composite
def toml_texts(draw: st.DrawFn) -> bytes:
    """Random and hostile TOML: bytes, text, deep arrays and inline tables, huge integers,
    a BOM, NULs, and plausible config lines."""
    kind = draw(st.sampled_from(["bytes", "text", "array", "table", "int", "lines"]))
    if kind == "bytes":
        return draw(st.binary(max_size=2000))
    if kind == "text":
        return draw(st.text(max_size=500)).encode("utf-8", "surrogatepass")
    if kind == "array":
        return ("seed = " + _hostile_nesting(draw, "[", "]") + "\n").encode()
    if kind == "table":
        depth = draw(st.sampled_from([2, 64, 65, 500, 3000]))
        return ("x = " + "{a = " * depth + "1" + "}" * depth + "\n").encode()
    if kind == "int":
        return f"seed = {'9' * draw(st.sampled_from([10, 4300, 5000, 100000]))}\n".encode()
    keys = st.sampled_from(["seed", "steps", "[safe]", "beta", "scene", "\ufeffseed", "a.b.c"])
    values = st.sampled_from(["0", "1e308", "inf", "nan", '"x"', "[1, 2]", "{}", "true", "'"])
    lines = draw(st.lists(st.tuples(keys, values), max_size=8))
    bom = draw(st.sampled_from([b"", b"\xef\xbb\xbf"]))
    return bom + "\n".join(f"{k} = {v}" for k, v in lines).encode()


@FUZZ
@given(data=toml_texts())
def test_config_files(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("toml") / "config.toml"
    path.write_bytes(data)
    result = outcome(lambda: read_toml(path))
    assert result is None or isinstance(result, dict)


@FUZZ
@given(text=st.one_of(st.text(max_size=300),
                      st.builds(lambda d: "seed=" + d, st.sampled_from(
                          ["[" * 3000 + "]" * 3000, "[" * 65 + "]" * 65, "{a=" * 400,
                           "9" * 5000, "[[1], [2]]"]))))
def test_set_overrides(text):
    outcome(lambda: parse_override(text))


@st.composite
def json_texts(draw: st.DrawFn) -> bytes:
    """Random and hostile JSON: bytes, deep arrays/objects, huge numbers, valid documents of
    the wrong shape, and a plausible status with odd fields."""
    kind = draw(st.sampled_from(["bytes", "deep", "object", "number", "status"]))
    if kind == "bytes":
        return draw(st.binary(max_size=1000))
    if kind == "deep":
        return ('{"state": "complete", "x": ' + _hostile_nesting(draw, "[", "]") + "}").encode()
    if kind == "object":
        depth = draw(st.sampled_from([10, 70, 2000]))
        return ('{"a": ' * depth + "1" + "}" * depth).encode()
    if kind == "number":
        return ("1" * draw(st.sampled_from([10, 5000, 100000]))).encode()
    status = {"state": draw(st.sampled_from(["complete", "running", "failed", "odd", 3])),
              "files": draw(st.sampled_from([[], ["a.png"], "x", [1], None])),
              "error": draw(st.sampled_from([None, "\x1b[2J", "x" * 1000])),
              "pid": draw(st.sampled_from([None, -1, 1, 2**70, "1"])),
              "host": draw(st.sampled_from(["", "elsewhere", None]))}
    return json.dumps(status).encode()


@FUZZ
@given(data=json_texts())
def test_status_json(tmp_path_factory, data):
    run = tmp_path_factory.mktemp("run")
    (run / "status.json").write_bytes(data)
    result = outcome(lambda: read_status(run))
    assert result is None or isinstance(result, dict)
    outcome(lambda: read_json(run / "status.json", "metrics file"))


@FUZZ
@given(lines=st.lists(json_texts(), max_size=4), cut=st.booleans())
def test_step_logs(tmp_path_factory, lines, cut):
    path = tmp_path_factory.mktemp("steps") / "steps.jsonl"
    good = [b'{"t": 0, "x": [1.0, 2.0]}', b'{"t": 1, "x": [3.0, 4.0]}']
    path.write_bytes(b"\n".join(good + lines) + (b"" if cut else b"\n"))
    outcome(lambda: read_records(path))
    outcome(lambda: read_steps(path))


def _small_log(n_objects: int = 2, T: int = 12) -> RobotLog:
    x = np.linspace(-0.1, 0.02, T)
    ee = pose_from_xy_yaw(x, 0.0, 0.12)
    objects = np.stack([pose_from_xy_yaw(np.array([0.0, 0.15])[:n_objects] + 0.001 * k,
                                         0.0, 0.0, 0.3) for k in range(T)])
    values = np.abs(np.random.default_rng(0).normal(0.0, 0.1, (T, n_objects)))
    return RobotLog(np.arange(T) * 0.1, ee, objects, values,
                    [f"bottle{i + 1}" for i in range(n_objects)])


CELLS = st.sampled_from(["0", "0.1", "-1", "1e308", "nan", "inf", "", "x", "1e999", "0x10",
                         "\x00", '"1"', "3.5", "1000", "360"])
COLUMNS = st.sampled_from(["t", "ee_x", "ee_y", "ee_z", "ee_qx", "ee_qy", "ee_qz", "ee_qw",
                           "bottle1_x", "bottle1_y", "bottle1_z", "bottle1_qx", "bottle1_qy",
                           "bottle1_qz", "bottle1_qw", "bottle1_tip_angle", "bottle1_radius",
                           "bottle1_tip_angel", "t_qw", "ee", "_qw", "a_qx", ""])


@st.composite
def csv_texts(draw: st.DrawFn) -> bytes:
    """CSV logs: a real log's text with random edits, random headers and rows, or bytes."""
    kind = draw(st.sampled_from(["edited", "random", "bytes"]))
    if kind == "bytes":
        return draw(st.binary(max_size=2000))
    if kind == "edited":
        buffer = io.StringIO()
        log = _small_log()
        buffer.write(",".join(log.columns()) + "\n")
        for row in log.table():
            buffer.write(",".join(repr(float(v)) for v in row) + "\n")
        text = buffer.getvalue()
        at = draw(st.integers(0, len(text)))
        edit = draw(st.sampled_from(["cut", "insert", "replace"]))
        piece = draw(st.sampled_from([",", "\n", "nan", "1e400", '"', "#", "\x00", "\ufeff",
                                      "# pairing: same-row\n", "# format_version: 99\n"]))
        if edit == "cut":
            return text[:at].encode()
        if edit == "insert":
            return (text[:at] + piece + text[at:]).encode("utf-8", "surrogatepass")
        return (text[:at] + piece + text[at + 1:]).encode("utf-8", "surrogatepass")
    header = draw(st.lists(COLUMNS, min_size=1, max_size=20))
    rows = draw(st.lists(st.lists(CELLS, min_size=len(header), max_size=len(header)),
                         max_size=6))
    return "\n".join(",".join(r) for r in [header, *rows]).encode("utf-8", "surrogatepass")


@FUZZ
@given(data=csv_texts(), unit=st.sampled_from([None, "rad", "deg"]))
def test_csv_logs(tmp_path_factory, data, unit):
    path = tmp_path_factory.mktemp("csv") / "log.csv"
    path.write_bytes(data)
    result = outcome(lambda: read_log(path, angle_unit=unit))
    assert result is None or isinstance(result, RobotLog)


class Archives(dict[str, bytes]):
    """The valid archives by name (shown by their names in a failing example)."""

    def __repr__(self) -> str:
        return f"Archives({', '.join(self)})"


@pytest.fixture(scope="module")
def archives(tmp_path_factory) -> Archives:
    """Valid archives to damage: a model file with its log's metadata, a GP, an NPZ log."""
    root = tmp_path_factory.mktemp("good")
    log = _small_log()
    model = MultiObjectModel.build(log.n_objects, object_radii=0.04, interaction_radius=0.1)
    for robot, objects, values in zip(*log.pairs(), strict=True):
        model.observe(robot, objects, values)
    save_model(model, root / "model.npz", log)
    gp = OnlineGP(RBF(0.3), noise_variance=1e-2)
    gp.add(np.random.default_rng(0).normal(size=(8, 2)), np.zeros(8))
    gp.save(root / "gp.npz")
    write_log(log, root / "log.npz")
    return Archives({name: (root / f"{name}.npz").read_bytes() for name in ("model", "gp", "log")})


LOADERS: dict[str, Callable[[Path], Any]] = {
    "model": load_model_file, "gp": OnlineGP.load, "log": read_log}

ARRAYS = st.one_of(
    st.builds(np.zeros, st.sampled_from([(), (0,), (3,), (2, 2), (10_000_000,), (4000, 4000)])),
    st.builds(lambda s: np.full(3, s), st.sampled_from([np.nan, np.inf, 1e308, -1.0, 0.0])),
    st.sampled_from([np.array("x"), np.array(["a", "\x1b[2J"]), np.array(3), np.array(True),
                     np.zeros(3, dtype=np.complex128), np.zeros((2, 7)), np.array([1, 2], "u1"),
                     np.zeros(5_000_000, dtype="U1")]))


def _rewritten(raw: bytes, key: str | None, value: np.ndarray | None, drop: bool) -> bytes:
    """``raw`` with array ``key`` replaced by ``value``, dropped, or (None) a new one added."""
    with np.load(io.BytesIO(raw)) as data:
        arrays = {k: data[k] for k in data.files}
    keys = sorted(arrays)
    name = keys[hash(key) % len(keys)] if key is not None else "junk"
    if drop:
        arrays.pop(name, None)
    elif value is not None:
        arrays[name] = value
    out = io.BytesIO()
    np.savez_compressed(out, **arrays)  # type: ignore[arg-type]
    return out.getvalue()


def _byte_damage(raw: bytes, at: int, how: str) -> bytes:
    at %= max(len(raw), 1)
    if how == "cut":
        return raw[:at]
    if how == "flip":
        return raw[:at] + bytes([raw[at] ^ 0xFF]) + raw[at + 1:]
    return raw[:at] + b"\x00" * 16 + raw[at:]


@FUZZ
@given(which=st.sampled_from(sorted(LOADERS)),
       edit=st.sampled_from(["array", "drop", "add", "bytes"]),
       key=st.text(max_size=3), value=ARRAYS, at=st.integers(0, 2**20),
       how=st.sampled_from(["cut", "flip", "insert"]))
def test_npz_files(tmp_path_factory, archives, which, edit, key, value, at, how):
    raw = archives[which]
    if edit == "bytes":
        data = _byte_damage(raw, at, how)
    else:
        data = _rewritten(raw, None if edit == "add" else key, value, edit == "drop")
    path = tmp_path_factory.mktemp("npz") / f"{which}.npz"
    path.write_bytes(data)
    outcome(lambda: LOADERS[which](path))


def _with_bomb(raw: bytes, key: str, rows: int = 200_000_000) -> bytes:
    """``raw`` with a member ``key`` whose header and directory record say ``rows`` float64
    (1.6 GB) while it holds a few bytes: a reader that trusts them and allocates before it
    checks anything takes 1.6 GB, beyond the test's memory limit. (A real zip bomb of that
    size takes seconds to build; the sizes are what a careful reader checks first.)"""
    with np.load(io.BytesIO(raw)) as data:
        arrays = {k: data[k] for k in data.files if k != key}
    out = io.BytesIO()
    np.savez(out, **arrays)  # type: ignore[arg-type]
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (rows,)})
    body = header.getvalue() + bytes(64)
    with zipfile.ZipFile(out, "a", compression=zipfile.ZIP_STORED) as archive:
        archive.writestr(f"{key}.npy", body)
    data = bytearray(out.getvalue())
    size = (len(header.getvalue()) + 8 * rows).to_bytes(4, "little")
    name = f"{key}.npy".encode()
    local = data.rfind(b"PK\x03\x04" + bytes(0), 0, data.rfind(name + body[:6]))
    central = data.rfind(b"PK\x01\x02", 0, data.rfind(name))
    data[local + 22:local + 26] = size  # uncompressed size, local header
    data[central + 24:central + 28] = size  # and the central directory's
    return bytes(data)


@pytest.fixture(scope="module")
def bombs(archives) -> dict[tuple[str, str], bytes]:
    keys = {"model": ["junk", "obj0/gp/X", "obj0/gp/packed", "meta/object_poses", "kind"],
            "gp": ["junk", "X", "packed", "y", "format"],
            "log": ["junk", "t", "ee_poses", "values", "object_names"]}
    return {(which, key): _with_bomb(archives[which], key)
            for which, ks in keys.items() for key in ks}


def test_npz_bombs_take_no_memory(tmp_path, bombs):
    """A member that claims 1.6 GB, unused or needed, is refused (or never read) before any of
    it is allocated."""
    for (which, key), data in bombs.items():
        path = tmp_path / f"{which}-{key.replace('/', '_')}.npz"
        path.write_bytes(data)
        with zipfile.ZipFile(path) as archive:  # the lie is in place
            assert archive.getinfo(f"{key}.npy").file_size > 1_600_000_000
        outcome(lambda path=path, which=which: LOADERS[which](path))
        # the eager reader (run data) reads the member and must refuse, not die, doing so
        outcome(lambda path=path: read_npz(path, "the data of an ocgp run", "run it again"))


@FUZZ
@given(data=st.binary(max_size=3000),
       suffix=st.sampled_from([".bag", ".mcap", ".db3", ""]),
       magic=st.sampled_from([b"", b"#ROSBAG V2.0\n", b"\x89MCAP0\r\n", b"SQLite format 3\x00"]))
def test_bags(tmp_path_factory, data, suffix, magic):
    path = tmp_path_factory.mktemp("bag") / f"run{suffix}"
    path.write_bytes(magic + data)
    outcome(lambda: read_bag(path, ee_topic="/ee", object_topics=["/b1"], angle_topic="/tips"))


def test_bag_directories_and_fifos(tmp_path):
    bag = tmp_path / "bagdir"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: 9}\n")
    os.mkfifo(bag / "run_0.db3")
    assert outcome(lambda: read_bag(bag, ee_topic="/ee", object_topics=["/b1"],
                                    angle_topic="/tips")) is None
