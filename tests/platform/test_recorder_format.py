"""results.csv's numbers (biouuv/cosim/recorder.py): every value written exactly, with the fewest digits.

The reference is Python's own shortest round-trip ``repr`` (CPython's correctly rounded dtoa): the recorder's
text must be the same decimal number as ``repr`` gives (so the same digits: shortest, correctly rounded) and must
read back to the same double, bit for bit (the sign of zero included).
"""

from __future__ import annotations

from decimal import Decimal
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from biouuv.cosim.recorder import CsvRecorder, format_numbers, read_results


def _assert_exact_and_shortest(values: np.ndarray) -> None:
    cells = format_numbers(values).decode("ascii").split(",")
    assert len(cells) == len(values)
    back = np.array([float(c) for c in cells])
    assert back.view(np.uint64).tolist() == values.view(np.uint64).tolist()  # same bits, -0.0 included
    for cell, value in zip(cells, values.tolist(), strict=True):
        assert Decimal(cell) == Decimal(repr(value)), (cell, repr(value))


def test_random_bit_patterns_read_back_exactly_with_the_digits_of_repr() -> None:
    """200 000 doubles drawn uniformly over the bit patterns (every exponent, subnormals, both signs)."""
    bits = np.random.default_rng(20261223).integers(0, 2**64, 200_000, dtype=np.uint64, endpoint=False)
    values = bits.view(np.float64)
    values = values[np.isfinite(values)]
    for chunk in np.array_split(values, 4000):
        _assert_exact_and_shortest(np.ascontiguousarray(chunk))


def test_edge_values() -> None:
    """Zero of both signs, the smallest subnormal, the largest double, every power of two, each power of ten
    and its two neighbours (where the spelling switches between positional and exponent forms)."""
    tens = 10.0 ** np.arange(-30, 31)
    edges = [0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 0.1, 1 / 3, 2.0**53 + 2]
    edges += [2.0**k for k in range(-1074, 1024)]
    edges += [*tens, *np.nextafter(tens, 0.0), *np.nextafter(tens, np.inf)]
    values = np.array(edges, dtype=float)
    _assert_exact_and_shortest(np.concatenate([values, -values]))


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, st.integers(1, 60), elements=st.floats(allow_nan=False, allow_infinity=False)))
def test_any_finite_row(values: np.ndarray) -> None:
    _assert_exact_and_shortest(np.ascontiguousarray(values))


def test_spelling() -> None:
    """Regression guard of the spelling the README documents, beside the exactness tests above (a lock update of
    orjson that changes it shows up here)."""
    row = np.array([1.0, -0.0, 0.5, 1e-6, 2.5e-05, 1e-4, 1e16, 123456789.0, 5e-324])
    assert format_numbers(row) == b"1.0,-0.0,0.5,1e-6,0.000025,0.0001,1e+16,123456789.0,5e-324"


def test_non_finite_values_are_written_as_repr_spells_them() -> None:
    row = np.array([1.0, np.nan, np.inf, -np.inf, 1e-6])
    assert format_numbers(row) == b"1.0,nan,inf,-inf,1e-06"


def test_recorder_rows_read_back_exactly(tmp_path: Path) -> None:
    """Through the recorder: time first, a text column quoted, every number back to the bit."""
    rng = np.random.default_rng(7)
    rows = rng.standard_normal((700, 3)) * 10.0 ** rng.integers(-8, 8, (700, 3))
    recorder = CsvRecorder(tmp_path / "results.csv", ["a", "label", "b"], block_rows=64, text_columns=[1])
    for k, (a, _, b) in enumerate(rows):
        recorder.append(k * 1e-3, (a, np.nan, b), {1: f'say "{k}", twice'})
    recorder.close()
    back = read_results(tmp_path / "results.csv")
    assert back["time"].tolist() == [k * 1e-3 for k in range(700)]
    assert back["a"].view(np.uint64).tolist() == rows[:, 0].view(np.uint64).tolist()
    assert back["b"].view(np.uint64).tolist() == rows[:, 2].view(np.uint64).tolist()
    assert back["label"][5] == 'say "5", twice'
