"""The one alignment of bags and live topics (:class:`StreamAligner`), on synthetic streams.

The reference is :func:`align_stream` on whole streams (what a bag gives);
the aligner fed the same messages in any order, whole or one at a time, gives
those rows bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from terratrac.io.bag_align import (
    DEFAULT_MAX_GAP_S,
    StreamAligner,
    align_matrix,
    align_row,
    align_stream,
)
from terratrac.io.bag_topics import map_channels, parse_topic_map

MAP = {"sinkage": "/s", "body_speed": "/v", "wheel_speed": "/w:J", "load": "/f"}
COLUMNS = {"/v": "body_speed_mps", "/w": "wheel_speed_radps", "/f": "wheel_load_kn"}
MS = 1_000_000


def streams(seed: int = 3) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The timeline at 20 Hz, three streams at 50, 100 and 7 Hz with offsets, jitter and a gap."""
    rng = np.random.default_rng(seed)

    def stream(period_ms: float, offset_ms: float, seconds: float = 3.0) -> np.ndarray:
        n = int(seconds * 1000 / period_ms)
        jitter = rng.integers(-300_000, 300_000, n)
        return (np.arange(n) * period_ms * MS + offset_ms * MS + jitter).astype(np.int64)

    out = {
        "/s": stream(50, 4),
        "/v": stream(20, 0),
        "/w": stream(10, 1.3),
        "/f": stream(1000 / 7, 9),
    }
    out["/w"] = out["/w"][(out["/w"] < 1_200 * MS) | (out["/w"] > 1_500 * MS)]  # a 0.3 s gap
    return {t: (s, rng.normal(1.0, 0.2, s.size)) for t, s in out.items()}


def aligner() -> StreamAligner:
    return StreamAligner(map_channels(parse_topic_map(MAP)), quiet_after_s=None)


def reference(data: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, np.ndarray]:
    """What a bag gives: each stream interpolated whole at the timeline's stamps."""
    line, sinkage = data["/s"]
    t_s = (line - line[0]) / 1e9
    out = {"time_s": t_s, "sinkage_m": sinkage}
    for topic, column in COLUMNS.items():
        stamps, values = data[topic]
        out[column] = align_stream(t_s, (stamps - line[0]) / 1e9, values)
    return out


def assert_same(batches: list, want: dict[str, np.ndarray]) -> None:
    done = [b for b in batches if b is not None]
    got_t = np.concatenate([b.time_s for b in done])
    np.testing.assert_array_equal(got_t, want["time_s"])
    for column in ("sinkage_m", *COLUMNS.values()):
        got = np.concatenate([b.columns[column] for b in done])
        np.testing.assert_array_equal(got, want[column], err_msg=column)


def test_whole_streams_give_align_stream_of_each() -> None:
    data = streams()
    core = aligner()
    batches = [core.extend(t, s, [v]) for t, (s, v) in data.items()]
    assert_same([*batches, core.flush()], reference(data))
    assert core.held == 0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_one_message_at_a_time_in_any_interleaving_gives_the_same_rows(seed: int) -> None:
    data = streams()
    queues = {t: list(zip(s.tolist(), v.tolist(), strict=True)) for t, (s, v) in data.items()}
    rng = np.random.default_rng(seed)
    core = aligner()
    batches = []
    while any(queues.values()):
        ready = [t for t, q in queues.items() if q]
        topic = ready[int(rng.integers(len(ready)))]
        stamp, value = queues[topic].pop(0)
        batches.append(core.add(topic, stamp, [value]))
    assert_same([*batches, core.flush()], reference(data))


def test_a_row_waits_for_a_topic_not_heard_yet() -> None:
    """The first timeline messages before any other stream: held, not taken as missing."""
    core = StreamAligner(map_channels(parse_topic_map(MAP)), quiet_after_s=1.0)
    for k in range(10):  # 0.45 s of timeline, nothing else yet
        assert core.add("/s", k * 50 * MS, [0.01]) is None
    assert core.held == 10
    for topic in ("/v", "/w"):
        for k in range(6):  # 10 Hz, the value 1 + t [s]
            assert core.add(topic, k * 100 * MS, [1.0 + k / 10]) is None
    batch = core.add("/f", 600 * MS, [3.0])
    assert batch is not None
    assert len(batch) == 10
    np.testing.assert_allclose(batch.columns["body_speed_mps"], 1.0 + np.arange(10) * 0.05)


def test_a_quiet_topic_stops_holding_the_rows() -> None:
    """Live: a topic not heard while the timeline ran on by quiet_after_s no longer holds rows."""
    core = StreamAligner(map_channels(parse_topic_map(MAP)), quiet_after_s=1.0)
    for topic in ("/v", "/w", "/f"):
        core.add(topic, 0, [1.0])
    core.add("/v", 5_000 * MS, [1.0])
    core.add("/w", 5_000 * MS, [1.0])  # /f falls silent after 0 s
    loads: list[float] = []
    for k in range(1, 40):
        batch = core.add("/s", k * 50 * MS, [0.01])
        loads += [] if batch is None else batch.columns["wheel_load_kn"].tolist()
        assert core.held <= 21  # up to 1 s of 20 Hz timeline
    assert len(loads) >= 18
    assert all(math.isnan(v) for v in loads)  # past the silent topic's last message


def _interp_reference(
    target: np.ndarray, source: np.ndarray, values: np.ndarray, max_gap_s: float
) -> np.ndarray:
    """numpy.interp of the stream, NaN outside it and across long gaps (exact times kept)."""
    order = np.argsort(source, kind="stable")
    t_src, v_src = source[order], values[order]
    last = np.append(t_src[1:] != t_src[:-1], True)
    t_src, v_src = t_src[last], v_src[last]
    out = np.interp(target, t_src, v_src)
    right = np.searchsorted(t_src, target, side="right")
    lo, hi = np.clip(right - 1, 0, t_src.size - 1), np.clip(right, 0, t_src.size - 1)
    exact = t_src[lo] == target
    inside = (target >= t_src[0]) & (target <= t_src[-1])
    out[~(inside & (exact | (t_src[hi] - t_src[lo] <= max_gap_s)))] = np.nan
    return out


@pytest.mark.parametrize("seed", range(5))
def test_align_matrix_is_numpy_interp_of_each_column_bit_for_bit(seed: int) -> None:
    """Duplicates, NaN and infinite values, plateaus, targets on and between samples."""
    rng = np.random.default_rng(seed)
    source = np.round(np.sort(rng.uniform(0, 2, 60)), 2)  # rounded: duplicate stamps
    target = np.concatenate([np.linspace(-0.1, 2.1, 90), source[::7]])
    columns = rng.normal(size=(60, 4)) * 10.0 ** rng.integers(-3, 4, 4)
    columns[7, 1] = np.nan
    columns[20, 2] = np.inf
    columns[30:34, 3] = 5.0  # a plateau
    columns[40, 0], columns[41, 0] = np.inf, np.inf
    got = align_matrix(target, source, columns, max_gap_s=0.05)
    for j in range(columns.shape[1]):
        want = _interp_reference(target, source, columns[:, j], 0.05)
        np.testing.assert_array_equal(got[:, j], want)
        np.testing.assert_array_equal(
            align_stream(target, source, columns[:, j], max_gap_s=0.05), want
        )


@pytest.mark.parametrize("seed", range(5))
def test_align_row_is_align_matrix_at_each_time_bit_for_bit(seed: int) -> None:
    """One time at a time in Python floats: duplicates, NaN, infinities, plateaus, gaps, ends."""
    rng = np.random.default_rng(seed)
    source = np.round(np.sort(rng.uniform(0, 2, 60)), 2)  # rounded: duplicate stamps
    target = np.concatenate([np.linspace(-0.1, 2.1, 90), source[::7], [source[0], source[-1]]])
    columns = rng.normal(size=(60, 4)) * 10.0 ** rng.integers(-3, 4, 4)
    columns[7, 1] = np.nan
    columns[20, 2] = np.inf
    columns[30:34, 3] = 5.0  # a plateau
    columns[40, 0], columns[41, 0] = np.inf, np.inf
    columns[50, 0], columns[51, 0] = -np.inf, np.inf
    want = align_matrix(target, source, columns, max_gap_s=0.05)
    flat, times = columns.ravel().tolist(), source.tolist()
    got = np.array([align_row(t, times, flat, 4, max_gap_s=0.05) for t in target.tolist()])
    np.testing.assert_array_equal(got, want)


def test_align_row_of_a_stream_without_messages_is_nan() -> None:
    got = align_row(0.5, [], [], 3)
    assert len(got) == 3
    assert all(math.isnan(v) for v in got)


GPS_MAP = {**MAP, "gps": "/fix"}


def test_a_gps_at_1_hz_is_interpolated_across_its_gaps() -> None:
    """A topic of positions only is interpolated across gaps up to position_max_gap_s."""
    core = StreamAligner(map_channels(parse_topic_map(GPS_MAP)), position_max_gap_s=1.5)
    assert core.max_gap_of("/fix") == 1.5
    assert core.max_gap_of("/v") == DEFAULT_MAX_GAP_S
    for topic in ("/v", "/w", "/f"):
        core.extend(topic, np.array([0, 3_000 * MS]), [np.array([1.0, 1.0])])
    fixes = np.array([0, 1_000 * MS, 2_000 * MS])
    core.extend("/fix", fixes, [np.array([36.0, 36.1, 36.2]), np.array([-97.0, -97.2, -97.4])])
    batch = core.extend("/s", np.arange(0, 2_000 * MS + 1, 250 * MS), [np.full(9, 0.01)])
    assert batch is not None
    t = batch.time_s
    np.testing.assert_allclose(batch.columns["lat_deg"], 36.0 + 0.1 * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch.columns["lon_deg"], -97.0 - 0.2 * t, rtol=0, atol=1e-12)


def test_a_gps_gap_longer_than_its_limit_is_nan() -> None:
    core = StreamAligner(map_channels(parse_topic_map(GPS_MAP)), position_max_gap_s=1.5)
    for topic in ("/v", "/w", "/f"):
        core.extend(topic, np.array([0, 3_000 * MS]), [np.array([1.0, 1.0])])
    core.extend("/fix", np.array([0, 2_000 * MS]), [np.array([36.0, 36.2]), np.array([0.0, 0.0])])
    batch = core.extend("/s", np.array([0, 1_000 * MS, 2_000 * MS]), [np.full(3, 0.01)])
    assert batch is not None
    lat = batch.columns["lat_deg"]
    assert (lat[0], lat[2]) == (36.0, 36.2)  # on a fix
    assert math.isnan(lat[1])  # inside the 2 s gap


def test_live_rows_wait_for_a_1_hz_gps_beyond_quiet_after_s() -> None:
    """A 1 Hz fix is not quiet after 1 s of timeline: the rows wait for it up to its gap."""
    core = StreamAligner(
        map_channels(parse_topic_map(GPS_MAP)), quiet_after_s=1.0, position_max_gap_s=1.5
    )
    for topic in ("/v", "/w", "/f"):
        core.add(topic, 5_000 * MS, [1.0])
    core.add("/fix", 0, [36.0, -97.0])
    emitted = 0
    for k in range(1, 26):  # 1.25 s of 20 Hz timeline, no second fix yet
        batch = core.add("/s", k * 50 * MS, [0.01])
        emitted += 0 if batch is None else len(batch)
    assert emitted == 0
    batch = core.add("/fix", 1_300 * MS, [36.13, -97.0])
    assert batch is not None
    assert len(batch) == 25
    stamps_s = batch.stamps_ns / 1e9  # time_s starts at the first timeline stamp, 0.05 s
    np.testing.assert_allclose(batch.columns["lat_deg"], 36.0 + 0.1 * stamps_s, atol=1e-12)
