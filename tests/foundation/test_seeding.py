import numpy as np
import pytest

from harness.seeding import Streams, episode_seed


def test_same_seed_same_draws():
    a = Streams(episode_seed(42, 3)).rng("sensor").normal(size=100)
    b = Streams(episode_seed(42, 3)).rng("sensor").normal(size=100)
    assert np.array_equal(a, b)


def test_episodes_and_streams_differ():
    base = Streams(episode_seed(42, 3)).rng("sensor").normal(size=100)
    other_episode = Streams(episode_seed(42, 4)).rng("sensor").normal(size=100)
    other_stream = Streams(episode_seed(42, 3)).rng("turbulence").normal(size=100)
    other_root = Streams(episode_seed(43, 3)).rng("sensor").normal(size=100)
    for x in (other_episode, other_stream, other_root):
        assert not np.array_equal(base, x)
        # independent streams: no meaningful correlation
        assert abs(np.corrcoef(base, x)[0, 1]) < 0.35


def test_using_one_stream_leaves_the_others_alone():
    s1 = Streams(episode_seed(7, 0))
    s1.rng("scenario").normal(size=1000)  # consume another stream heavily
    a = s1.rng("sensor").uniform(size=10)
    b = Streams(episode_seed(7, 0)).rng("sensor").uniform(size=10)
    assert np.array_equal(a, b)


def test_episode_seed_is_order_free():
    forward = [Streams(episode_seed(5, i)).int_seed("turbulence") for i in range(10)]
    backward = [Streams(episode_seed(5, i)).int_seed("turbulence") for i in reversed(range(10))][::-1]
    assert forward == backward
    assert len(set(forward)) == 10
    assert all(0 < s < 2**31 for s in forward)


def test_bad_seed_inputs():
    with pytest.raises(ValueError):
        episode_seed(-1, 0)
    with pytest.raises(ValueError):
        Streams.from_seed(1).rng("")
