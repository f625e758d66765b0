import json
import struct
import zipfile

import numpy as np
import pytest

from multiped_lite.logic import Experience, FormatError, SPISearch, Vocabulary
from multiped_lite.logic.synthetic import planted_experience


def test_record_and_late_reward():
    exp = Experience(n_inputs=2)
    for t in range(1, 6):
        exp.record(t, [t % 3, (t - 1) % 3], [0, 1, 2])
    assert len(exp) == 15 and exp.n_rewarded == 0
    assert np.all(np.isnan(exp.reward))
    assert exp.assign_reward(2, 3, 0.5) == 6
    assert exp.assign_reward(3, 4, 1.0) == 3  # tick 3 already rewarded: only tick 4
    r = exp.reward.reshape(5, 3)[:, 0]
    assert np.isnan(r[0]) and r[1] == r[2] == 0.5 and r[3] == 1.0 and np.isnan(r[4])
    assert list(exp.cycle.reshape(5, 3)[:, 0]) == [-1, 0, 0, 1, -1]
    assert exp.n_cycles == 2
    assert list(exp.neuron[:3]) == [0, 1, 2]
    assert exp.assign_reward(100, 200, 1.0) == 0
    with pytest.raises(ValueError):
        exp.assign_reward(3, 2, 1.0)
    with pytest.raises(ValueError):
        exp.assign_reward(1, 1, float("nan"))
    assert "tick" in exp.head(3) and "Experience(15 records" in repr(exp)


def test_ticks_must_not_decrease_and_shapes_checked():
    exp = Experience(n_inputs=2)
    exp.record(5, [0, 0], [0, 0])
    with pytest.raises(ValueError, match="non-decreasing"):
        exp.record(4, [0, 0], [0, 0])
    with pytest.raises(ValueError, match="inputs"):
        exp.record(6, [0, 0, 0], [0, 0])


def test_unrewarded_records_are_never_used():
    voc = Vocabulary("SLSLSL", 2, (2, 2))
    exp = planted_experience(600, random_state=3)
    base = SPISearch(voc).fit(exp).rules_
    # append many unrewarded records of a misleading kind: they must not matter
    last = exp.last_tick
    for t in range(last + 1, last + 200):
        exp.record(t, [0, 0], [0] * 6)
    again = SPISearch(voc).fit(exp).rules_
    assert again.same_as(base)


def test_window_keeps_most_recent_records():
    exp = Experience(n_inputs=1, window=50, capacity=16)
    for t in range(1, 101):
        exp.record(t, [t % 2], [t % 3, (t + 1) % 3])
        if t % 5 == 0:
            exp.assign_reward(t - 4, t, float(t))
    assert len(exp) == 50 and exp.n_dropped == 150
    assert list(exp.tick[:2]) == [76, 76] and exp.tick[-1] == 100
    assert np.all(exp.reward[exp.tick == 100] == 100.0)
    assert np.all(exp.reward[exp.tick == 80] == 80.0)


def test_save_load_round_trip_is_exact(tmp_path):
    exp = planted_experience(300, random_state=1)
    exp.record(exp.last_tick + 1, [1, 0], [1] * 6)  # unrewarded records survive too
    p = tmp_path / "exp.npz"
    exp.save(p)
    back = Experience.load(p)
    assert back.equals(exp)
    assert np.array_equal(back.reward, exp.reward, equal_nan=True)
    # later rewards keep numbering cycles where the original left off
    assert back.assign_reward(back.last_tick, back.last_tick, 1.0) == 6
    assert back.cycle[-1] == exp._next_cycle


def test_windowed_round_trip(tmp_path):
    exp = Experience(n_inputs=1, window=20)
    for t in range(1, 40):
        exp.record(t, [t % 2], [0, 1])
    exp.assign_reward(30, 35, 2.0)
    exp.save(tmp_path / "w.npz")
    back = Experience.load(tmp_path / "w.npz")
    assert back.equals(exp) and back.window == 20


def _rewrite_header(src, dst, **changes):
    with np.load(src, allow_pickle=False) as d:
        arrays = {k: d[k] for k in d.files}
    head = json.loads(arrays["__header__"].tobytes())
    head.update(changes)
    arrays["__header__"] = np.frombuffer(json.dumps(head).encode(), np.uint8)
    np.savez(dst, **arrays)


def _data_start(data: bytes, info: zipfile.ZipInfo) -> int:
    """Offset of a zip member's compressed data (after its local header)."""
    o = info.header_offset
    name_len, extra_len = struct.unpack("<HH", data[o + 26 : o + 30])
    return o + 30 + name_len + extra_len


def test_corrupt_and_foreign_files_raise_clear_errors(tmp_path):
    exp = planted_experience(100, random_state=0)
    good = tmp_path / "good.npz"
    exp.save(good)
    data = good.read_bytes()

    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match="not a readable"):
        Experience.load(truncated)

    text = tmp_path / "text.npz"
    text.write_text("hello")
    with pytest.raises(FormatError):
        Experience.load(text)

    plain = tmp_path / "plain.npz"
    np.savez(plain, a=np.zeros(3))
    with pytest.raises(FormatError, match="no header"):
        Experience.load(plain)

    newer = tmp_path / "newer.npz"
    _rewrite_header(good, newer, version=99)
    with pytest.raises(FormatError, match="version 99"):
        Experience.load(newer)

    other = tmp_path / "other.npz"
    _rewrite_header(good, other, format="something.else")
    with pytest.raises(FormatError, match="expected a 'multiped-lite.experience'"):
        Experience.load(other)

    wrong_n = tmp_path / "wrong_n.npz"
    _rewrite_header(good, wrong_n, n_records=5)
    with pytest.raises(FormatError, match="column"):
        Experience.load(wrong_n)

    # flip bytes inside the compressed payload: zip CRC / zlib / header checks catch it
    # (not in a local header's size fields, which zip readers ignore)
    with zipfile.ZipFile(good) as zf:
        infos = zf.infolist()[1:4]
    for pos in [_data_start(data, i) + i.compress_size // 2 for i in infos]:
        flipped = tmp_path / f"flipped{pos}.npz"
        b = bytearray(data)
        b[pos] ^= 0xFF
        flipped.write_bytes(bytes(b))
        with pytest.raises(FormatError):
            Experience.load(flipped)

    with pytest.raises(FileNotFoundError):
        Experience.load(tmp_path / "missing.npz")


def test_assign_reward_only_to_some_records():
    exp = Experience(n_inputs=1)
    for t in (1, 2):
        exp.record(t, [0], [0, 1, 2])
    n = exp.assign_reward(1, 2, 0.5, only=[(1, 0), (2, 2)])
    assert n == 2
    assert exp.cycle.tolist() == [0, -2, -2, -2, -2, 0]
    assert np.isnan(exp.reward[1]) and exp.reward[0] == exp.reward[5] == 0.5
    assert exp.n_rewarded == 2 and exp.n_cycles == 1
    assert exp.assign_reward(1, 2, 1.0) == 0  # excluded records never get a reward
