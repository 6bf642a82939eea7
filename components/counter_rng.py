"""Counter-based random numbers, the same bit for bit in Python and in C (issue 18, "Random numbers").

Every seeded draw of the vehicle components (``JointSensor`` noise, ``TorqueDisturbance``'s random shape) is
a pure function of (seed, stream, index): no generator state, so the pythonfmu FMUs, the native FMUs, the
monolithic references and a restored FMU state all give the same draw for the same index.

The block function is **Philox4x64-10** (Salmon, Moraes, Dror & Shaw, "Parallel random numbers: as easy
as 1, 2, 3", SC 2011; the Random123 library's reference algorithm): a 256-bit counter c = (c0, c1, c2, c3)
and a 128-bit key k = (k0, k1) give four 64-bit words. Here

    key     = (seed mod 2^64, stream)                 stream: one constant per use, below
    block b = Philox4x64-10(counter = (b, 0, 0, 0), key)
    word i  = block(i // 4)[i mod 4]
    u_i     = 2 · (word_i >> 11) · 2^−53 − 1          ∈ [−1, 1), 53 random bits, exact in IEEE double

Python evaluates the block with numpy's own Philox bit generator (an independent, maintained
implementation; numpy's ``Philox(counter=c)`` returns the block of c + 1, hence the offset below); C with
``counter_rng.h`` beside this file, a plain C99 transcription of the same algorithm that the native FMUs
compile. ``tests/platform/test_counter_rng.py`` checks numpy against Random123's published known-answer
vector and the C header against numpy, word for word.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

MASK64 = (1 << 64) - 1
MASK256 = (1 << 256) - 1

#: stream numbers (the key's second word): distinct per use, so equal seeds give unrelated sequences
STREAM_JOINT_SENSOR = 1
STREAM_TORQUE_DISTURBANCE = 2


def philox_block(seed: int, stream: int, block: int) -> NDArray[np.uint64]:
    """Philox4x64-10 of counter (block, 0, 0, 0) and key (seed mod 2^64, stream): four 64-bit words."""
    key = (int(seed) & MASK64) | ((int(stream) & MASK64) << 64)
    generator = np.random.Philox(key=key, counter=(int(block) - 1) & MASK256)
    return generator.random_raw(4)


def unit_uniforms(seed: int, stream: int, first: int, count: int) -> NDArray[np.float64]:
    """Draws u_first … u_(first+count−1) ∈ [−1, 1) of (seed, stream) (module docstring)."""
    first, count = int(first), int(count)
    if first < 0 or count < 0:
        raise ValueError(f"draw indices must be >= 0, got first={first}, count={count}")
    blocks = range(first // 4, (first + count + 3) // 4)
    words = np.concatenate([philox_block(seed, stream, b) for b in blocks]) if count else np.empty(0, np.uint64)
    words = words[first % 4 : first % 4 + count]
    return 2.0 * ((words >> np.uint64(11)).astype(np.float64) * 2.0**-53) - 1.0


def unit_uniform(seed: int, stream: int, index: int) -> float:
    """One draw u_index ∈ [−1, 1) of (seed, stream)."""
    return float(unit_uniforms(seed, stream, index, 1)[0])
