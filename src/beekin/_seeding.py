"""The one seeding scheme of every entry point, solver and experiment.

A user's `seed` is an int >= 0, a numpy Generator or None. It becomes a root entropy (an int; a
Generator is drawn from once, None draws fresh entropy), and target i of any call -- the only
target of `solve`, row i of `solve_batch`, pose i of `solve_path`, run i of an experiment -- gets
the 64-bit kernel seed ``SeedSequence(root).spawn(i + 1)[i].generate_state(1, np.uint64)[0]``,
computed by the compiled copy in _kernels/seeding.py. The same seed therefore gives the same answer
for target i whatever the entry point, the number of workers or the order of work.
"""

from __future__ import annotations

import functools

import numpy as np

from ._kernels.seeding import child_seeds
from .exceptions import InvalidInputError


def check_seed(seed) -> None:
    """Raise InvalidInputError unless seed is None, an int >= 0 or a numpy Generator."""
    if seed is None or isinstance(seed, np.random.Generator):
        return
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError(f"seed must be a non-negative integer, a numpy Generator or None; got {seed!r}")


def root_entropy(seed) -> int:
    """The int entropy of a seed: the int itself, one draw of a Generator, or fresh entropy for None."""
    check_seed(seed)
    if seed is None:
        return int(np.random.SeedSequence().entropy)
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(0, 2**63))
    return int(seed)


def entropy_words(entropy: int) -> np.ndarray:
    """A non-negative int -> its little-endian uint32 words (numpy's coercion; 0 -> [0])."""
    words = []
    entropy = int(entropy)
    while True:
        words.append(entropy & 0xFFFFFFFF)
        entropy >>= 32
        if entropy == 0:
            break
    return np.array(words, dtype=np.uint32)


def seed_words(seed) -> np.ndarray:
    """The little-endian uint32 words (k,) of a seed's root entropy (read-only): what the compiled
    entry calls derive target 0's kernel seed from (the same seed as kernel_seed)."""
    words = _WORDS.get(seed) if isinstance(seed, int) and not isinstance(seed, bool) else None
    if words is not None:
        return words
    if seed is None or isinstance(seed, np.random.Generator):
        words = entropy_words(root_entropy(seed))
        words.setflags(write=False)  # (read-only as every seed's words: one compiled signature)
        return words
    check_seed(seed)
    words = _int_words(int(seed))
    if len(_WORDS) < 4096:
        _WORDS[int(seed)] = words
    return words


def entry_seed(seed, no_words: np.ndarray) -> tuple[np.ndarray, int]:
    """(words, seed) as the compiled entries take a seed to derive target 0's kernel seed from
    (_kernels/entry.hybrid_checked with derive True): an int seed below 2**32 as itself with
    `no_words` (the read-only empty uint32 array the entry was compiled for), any other seed by
    its words (seed_words) and 0; the same kernel seed either way."""
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and 0 <= seed < 4294967296:
        return no_words, int(seed)
    return seed_words(seed), 0


_WORDS: dict = {}  # int seed -> its words (read-only arrays), the first 4096 distinct seeds


@functools.lru_cache(maxsize=4096)
def _int_words(entropy: int) -> np.ndarray:
    words = entropy_words(entropy)
    words.setflags(write=False)
    return words


def kernel_seeds(seed, count: int, start: int = 0) -> np.ndarray:
    """(count,) uint64 kernel seeds of targets start .. start + count - 1 (see the module text)."""
    return child_seeds(entropy_words(root_entropy(seed)), int(count), int(start))


@functools.lru_cache(maxsize=4096)
def _first_seed(entropy: int) -> int:
    return int(child_seeds(entropy_words(entropy), 1, 0)[0])


def kernel_seed(seed) -> int:
    """The kernel seed of target 0 (a single solve) as a Python int in [0, 2**64)."""
    if type(seed) is int and seed >= 0:
        return _first_seed(seed)  # cached: repeated solves with one int seed skip the hashing
    return _first_seed(root_entropy(seed))
