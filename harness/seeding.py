"""One root seed, split into per-episode seeds and named, independent streams.

There is no global RNG in the harness. A campaign has one root seed; episode
``i`` gets ``SeedSequence(root, spawn_key=(i,))`` whatever order episodes run
in; each episode derives named streams (``"scenario"``, ``"turbulence"``,
``"sensor"``, ``"detector"`` ...) by appending a stable hash of the name to the
spawn key, so adding a stream never changes the draws of another.
"""

from __future__ import annotations

import zlib

import numpy as np

STREAMS = ("scenario", "turbulence", "sensor", "latency", "detector", "estimator", "controller", "texture", "gps", "occluder", "camera", "platform", "depth")


def _name_key(name: str) -> int:
    if not name or not isinstance(name, str):
        raise ValueError(f"stream name must be a non-empty string, got {name!r}")
    return zlib.crc32(name.encode("utf-8"))


def episode_seed(root_seed: int, index: int) -> np.random.SeedSequence:
    """The seed sequence of episode ``index`` of a campaign with ``root_seed``."""
    if root_seed < 0 or index < 0:
        raise ValueError(f"seeds and indices must be non-negative, got root={root_seed} index={index}")
    return np.random.SeedSequence(int(root_seed), spawn_key=(int(index),))


class Streams:
    """Named random streams derived from one seed sequence.

    >>> s = Streams(episode_seed(7, 0))
    >>> g = s.rng("sensor")        # a numpy Generator (PCG64)
    >>> n = s.int_seed("turbulence")  # a 31-bit integer for JSBSim
    """

    def __init__(self, seq: np.random.SeedSequence):
        self.seq = seq

    @classmethod
    def from_seed(cls, seed: int) -> Streams:
        return cls(np.random.SeedSequence(int(seed)))

    def child(self, name: str) -> np.random.SeedSequence:
        return np.random.SeedSequence(self.seq.entropy, spawn_key=tuple(self.seq.spawn_key) + (_name_key(name),))

    def rng(self, name: str) -> np.random.Generator:
        return np.random.Generator(np.random.PCG64(self.child(name)))

    def int_seed(self, name: str) -> int:
        """A positive 31-bit integer, for libraries that take an int seed."""
        return int(self.child(name).generate_state(1, dtype=np.uint32)[0] & 0x7FFFFFFF) or 1

    def key(self) -> str:
        """A printable identity of this seed sequence, for provenance."""
        return f"{self.seq.entropy}:{'/'.join(str(k) for k in self.seq.spawn_key)}"
