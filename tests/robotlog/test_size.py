"""Log sizes found without parsing, and the GP size check that comes before any allocation
(the limits and messages in full are in tests/test_loaders.py)."""

from __future__ import annotations

import pytest

from ocgp.errors import InvalidInputError
from ocgp.robotlog import check_fit_size, peek_rows, write_log


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_peek_rows_counts_without_parsing(tmp_path, make_log, suffix):
    path = write_log(make_log(T=17), tmp_path / f"log{suffix}")
    assert peek_rows(path) == (17, True)
    assert peek_rows(tmp_path / "missing.csv") is None
    (tmp_path / "bad.npz").write_bytes(b"not an archive")
    assert peek_rows(tmp_path / "bad.npz") is None


def test_check_fit_size_counts_pairs_stride_and_boundary_samples():
    check_fit_size("log", 20_001)  # 20,000 pairs: exactly the limit
    check_fit_size("log", 20_000, same_row=True)
    with pytest.raises(InvalidInputError, match=r"log has 20,001 rows.*use stride=2"):
        check_fit_size("log", 20_001, same_row=True)
    with pytest.raises(InvalidInputError, match=r"\+ 63 boundary samples"):
        check_fit_size("log", 20_001, interaction_radius=0.1, boundary_spacing=0.01)
    check_fit_size("log", 40_001, stride=2)
    with pytest.raises(InvalidInputError, match="stride must be an integer >= 1"):
        check_fit_size("log", 10, stride=0)
