"""The counter-based generator (components/counter_rng.py and its C twin counter_rng.h).

Independent references: Random123's published known-answer vectors for Philox4x64-10 (numpy's Philox is
checked against them), then the C header, compiled here with gcc (both 128-bit product paths), against
numpy word for word and draw for draw.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from biouuv.components import counter_rng
from biouuv.components.counter_rng import philox_block, unit_uniform, unit_uniforms

HEADER_DIR = Path(counter_rng.__file__).resolve().parent

#: Random123 kat_vectors, philox4x64 with 10 rounds: (counter words, key words) -> output words
KNOWN_ANSWERS = [
    ((0, 0, 0, 0), (0, 0), (0x16554D9ECA36314C, 0xDB20FE9D672D0FDC, 0xD7E772CEE186176B, 0x7E68B68AEC7BA23B)),
    (
        (0x243F6A8885A308D3, 0x13198A2E03707344, 0xA4093822299F31D0, 0x082EFA98EC4E6C89),
        (0x452821E638D01377, 0xBE5466CF34E90C6C),
        (0xA528F45403E61D95, 0x38C72DBD566E9788, 0xA5A1610E72FD18B5, 0x57BD43B5E52B7FE6),
    ),
]

C_PROGRAM = r"""
#include <stdio.h>
#include <inttypes.h>
#include "counter_rng.h"
int main(void) {
    uint64_t c[4], k[2], out[4], seed, stream, index;
    char kind;
    while (scanf(" %c", &kind) == 1) {
        if (kind == 'B') {
            if (scanf("%" SCNx64 " %" SCNx64 " %" SCNx64 " %" SCNx64 " %" SCNx64 " %" SCNx64,
                      &c[0], &c[1], &c[2], &c[3], &k[0], &k[1]) != 6) return 1;
            biouuv_philox4x64_10(c, k, out);
            printf("%016" PRIx64 " %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", out[0], out[1], out[2], out[3]);
        } else {
            if (scanf("%" SCNu64 " %" SCNu64 " %" SCNu64, &seed, &stream, &index) != 3) return 1;
            printf("%a\n", biouuv_unit_uniform(seed, stream, index));
        }
    }
    return 0;
}
"""


def test_numpy_philox_gives_random123s_known_answers() -> None:
    for counter, key, expected in KNOWN_ANSWERS:
        c = sum(w << (64 * i) for i, w in enumerate(counter))
        k = key[0] | (key[1] << 64)
        words = np.random.Philox(key=k, counter=(c - 1) % (1 << 256)).random_raw(4)
        assert [int(w) for w in words] == list(expected)
    # the module's block function is that with counter (b, 0, 0, 0)
    assert [int(w) for w in philox_block(0, 0, 0)] == list(KNOWN_ANSWERS[0][2])


def test_draws_are_uniform_on_minus_one_to_one_and_depend_on_seed_and_stream() -> None:
    u = unit_uniforms(7, 1, 0, 40_000)
    assert u.min() >= -1.0 and u.max() < 1.0
    # mean 0 and variance 1/3 of U(-1, 1), within 4 standard errors
    assert abs(u.mean()) < 4 * np.sqrt(1 / 3 / u.size)
    assert abs(u.var() - 1 / 3) < 4 * np.sqrt(4 / 45 / u.size)
    assert not np.array_equal(u[:8], unit_uniforms(8, 1, 0, 8))
    assert not np.array_equal(u[:8], unit_uniforms(7, 2, 0, 8))


def test_a_draw_is_a_function_of_its_index_alone() -> None:
    whole = unit_uniforms(3, 2, 0, 23)
    assert np.array_equal(unit_uniforms(3, 2, 5, 11), whole[5:16])
    assert unit_uniform(3, 2, 17) == whole[17]
    with pytest.raises(ValueError, match="draw indices"):
        unit_uniforms(3, 2, -1, 2)


@pytest.mark.c_fixtures
@pytest.mark.parametrize("force_portable_product", [False, True], ids=["int128", "32-bit-halves"])
def test_the_c_header_gives_numpys_words_and_draws(tmp_path: Path, force_portable_product: bool) -> None:
    gcc = shutil.which("gcc")
    assert gcc, "gcc is needed (tests/conftest.py stops the run before this)"
    source = tmp_path / "rng.c"
    source.write_text(C_PROGRAM)
    exe = tmp_path / "rng"
    flags = ["-DBIOUUV_NO_INT128"] if force_portable_product else []
    subprocess.run(
        [
            gcc,
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            *flags,
            "-I",
            str(HEADER_DIR),
            str(source),
            "-o",
            str(exe),
        ],
        check=True,
    )
    rng = np.random.default_rng(2026)
    blocks = [
        (tuple(int(x) for x in rng.integers(0, 2**64, 4, dtype=np.uint64)), (int(a), int(b)))
        for a, b in rng.integers(0, 2**64, (50, 2), dtype=np.uint64)
    ]
    blocks += [(c, k) for c, k, _ in KNOWN_ANSWERS]
    draws = [(0, 1, i) for i in range(12)] + [(2**64 - 1, 2, 2**40 + 3), (12345, 1, 999_999), (2**63, 7, 5)]
    lines = [f"B {' '.join(f'{w:x}' for w in c)} {k[0]:x} {k[1]:x}" for c, k in blocks]
    lines += [f"U {s} {st} {i}" for s, st, i in draws]
    out = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True)
    got = out.stdout.split("\n")
    for (counter, key), line in zip(blocks, got, strict=False):
        c = sum(w << (64 * i) for i, w in enumerate(counter))
        expected = np.random.Philox(key=key[0] | (key[1] << 64), counter=(c - 1) % (1 << 256)).random_raw(4)
        assert [int(w, 16) for w in line.split()] == [int(w) for w in expected]
    for (seed, stream, index), line in zip(draws, got[len(blocks) :], strict=False):
        assert float.fromhex(line) == unit_uniform(seed, stream, index)
