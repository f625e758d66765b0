"""Bad files and bad data give one clear error naming the value; no file is left changed.

The table builds every bad file from small real ones made here (a few lite ticks of a
4-module logic network with a checkpoint, its experience, the rules of a planted search)
and checks, for each case: the exception type, a message naming the offending field or
value, and that the bad file (and every other file) is byte for byte what it was.
"""

import json
import os
import struct
import zipfile

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.checkpoint import CheckpointError, read_checkpoint, resume
from multiped_lite.logic import (
    Experience,
    FormatError,
    LogicNetwork,
    LogicNeuron,
    RuleSet,
    SPISearch,
    Vocabulary,
)
from multiped_lite.logic.synthetic import planted_experience
from multiped_lite.train import train

SPEC = RobotSpec(pattern="SLSL")
TICKS, SAVED_AT = 40, 30


def _network():
    return LogicNetwork("SLSL", random_state=3)


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """The good files: checkpoint, experience, rules; and the uninterrupted run."""
    d = tmp_path_factory.mktemp("good")
    ckpt = d / "run.npz"
    legacy, stale = d / "run.npz.tmp", d / ".run.npz.999999999.tmp"
    legacy.write_bytes(b"left by a killed writer of an older version")
    stale.write_bytes(b"left by a killed writer")
    whole = train(make_env("lite", spec=SPEC), _network(), TICKS, seed=1, eval_every=0)
    net = _network()
    train(
        make_env("lite", spec=SPEC),
        net,
        TICKS,
        seed=1,
        eval_every=0,
        checkpoint_path=ckpt,
        checkpoint_every=SAVED_AT,
    )
    assert not legacy.exists() and not stale.exists(), "stale temporaries are cleaned"
    exp = d / "exp.npz"
    net.experience_.save(exp)
    rules = d / "rules.json"
    fitted = SPISearch(Vocabulary("SLSLSL", 2, (2, 2))).fit(planted_experience(400, random_state=0))
    assert len(fitted.rules_.accepted()) >= 2
    fitted.rules_.save(rules)
    return {"checkpoint": ckpt, "experience": exp, "rules": rules, "whole": whole, "dir": d}


# ---------------------------------------------------------------------- file builders
def _npz_arrays(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _ckpt_header(header=None, text=None):
    """A checkpoint with the header changed by `header(h)` (or replaced by `text`)."""

    def build(src, dst):
        arrays = _npz_arrays(src)
        h = json.loads(str(arrays.pop("header")))
        if header is not None:
            header(h)
        np.savez(dst, header=np.array(json.dumps(h) if text is None else text), **arrays)

    return build


def _ckpt_state(change):
    """A checkpoint whose controller state is changed by `change(state)`."""
    return _ckpt_header(lambda h: change(h["controller"]["state"]))


def _set(key, value):
    def change(d):
        d[key] = value

    return change


def _drop(key):
    return lambda d: d.pop(key)


def _truncate(fraction):
    def build(src, dst):
        data = src.read_bytes()
        dst.write_bytes(data[: int(len(data) * fraction)])

    return build


def _flip(member, where=0.5):
    """Flip one byte in the stored data of a zip member (not its size fields)."""

    def build(src, dst):
        data = bytearray(src.read_bytes())
        with zipfile.ZipFile(src) as zf:
            info = zf.getinfo(member + ".npy")
        o = info.header_offset
        name_len, extra_len = struct.unpack("<HH", data[o + 26 : o + 30])
        data[o + 30 + name_len + extra_len + int(info.compress_size * where)] ^= 0x5A
        dst.write_bytes(bytes(data))

    return build


def _exp_header(change=None, text=None):
    """An experience file with its header changed (or replaced by `text`)."""

    def build(src, dst):
        arrays = _npz_arrays(src)
        h = json.loads(arrays["__header__"].tobytes())
        if change is not None:
            change(h)
        blob = (json.dumps(h) if text is None else text).encode()
        arrays["__header__"] = np.frombuffer(blob, np.uint8)
        np.savez_compressed(dst, **arrays)

    return build


def _exp_column(name, change):
    def build(src, dst):
        arrays = _npz_arrays(src)
        arrays[name] = change(arrays[name].copy())
        np.savez_compressed(dst, **arrays)

    return build


def _forged_column(src, dst):
    """A 'tick' column whose npy header claims 10**12 records over a few bytes."""
    arrays = _npz_arrays(src)
    with zipfile.ZipFile(dst, "w") as zf:
        for k, a in arrays.items():
            with zf.open(k + ".npy", "w") as f:
                if k == "tick":
                    head = {"descr": "<i8", "fortran_order": False, "shape": (10**12,)}
                    np.lib.format.write_array_header_1_0(f, head)
                    f.write(b"\0" * 64)
                else:
                    np.lib.format.write_array(f, a)


def _rules_doc(change):
    def build(src, dst):
        doc = json.loads(src.read_text())
        change(doc)
        dst.write_text(json.dumps(doc))

    return build


def _rules_text(old, new):
    def build(src, dst):
        text = src.read_text()
        assert old in text
        dst.write_text(text.replace(old, new, 1))

    return build


def _rule(k, key, value):
    return _rules_doc(lambda doc: doc["rules"][k].__setitem__(key, value))


def _last_rule_premise(p):
    return _rules_doc(lambda doc: doc["rules"][-1]["premise"].__setitem__(0, p))


_NESTED = "[" * 100_000 + "]" * 100_000

# ---------------------------------------------------------------------- the table
# (id, good file, builder, loader, exception, words the message must hold)
CKPT_FIELDS = [
    "sim",
    "spec",
    "env_options",
    "seed",
    "tick",
    "total_ticks",
    "eval_every",
    "faults_at",
    "controller",
    "cycles",
    "greedy",
    "controller_s",
    "sim_s",
]
FILE_CASES = [
    *[
        (f"ckpt-missing-{k}", "checkpoint", _ckpt_header(_drop(k)), "read", CheckpointError, k)
        for k in CKPT_FIELDS
    ],
    *[
        (f"ckpt-truncated-{f}", "checkpoint", _truncate(f), "read", CheckpointError, "readable")
        for f in (0.1, 0.5, 0.9, 0.999)
    ],
    *[
        (f"ckpt-flipped-{m}", "checkpoint", _flip(m), "read", CheckpointError, "CRC")
        for m in ("header", "obs", "actions", "forward_m", "ctl.exp.reward")
    ],
    ("ckpt-flipped-resume", "checkpoint", _flip("obs", 0.9), "resume", CheckpointError, "CRC"),
    ("ckpt-truncated-resume", "checkpoint", _truncate(0.5), "resume", CheckpointError, "readable"),
    (
        "ckpt-total-ticks-huge",
        "checkpoint",
        _ckpt_header(_set("total_ticks", 10**13)),
        "read",
        CheckpointError,
        "total_ticks=10000000000000",
    ),
    (
        "ckpt-total-ticks-text",
        "checkpoint",
        _ckpt_header(_set("total_ticks", "40")),
        "read",
        CheckpointError,
        "total_ticks='40'",
    ),
    (
        "ckpt-tick-past-total",
        "checkpoint",
        _ckpt_header(_set("tick", TICKS + 1)),
        "read",
        CheckpointError,
        f"tick={TICKS + 1}",
    ),
    (
        "ckpt-tick-float",
        "checkpoint",
        _ckpt_header(_set("tick", 2.5)),
        "read",
        CheckpointError,
        "tick=2.5",
    ),
    (
        "ckpt-tick-short",
        "checkpoint",
        _ckpt_header(_set("tick", 7)),
        "read",
        CheckpointError,
        "not 7 ticks long",
    ),
    ("ckpt-seed", "checkpoint", _ckpt_header(_set("seed", -1)), "read", CheckpointError, "seed=-1"),
    (
        "ckpt-spec-text",
        "checkpoint",
        _ckpt_header(_set("spec", "x")),
        "read",
        CheckpointError,
        "spec='x'",
    ),
    (
        "ckpt-spec-levels",
        "checkpoint",
        _ckpt_header(lambda h: h["spec"].__setitem__("n_levels", 1)),
        "read",
        CheckpointError,
        "n_levels=1",
    ),
    (
        "ckpt-other-robot-spec",
        "checkpoint",
        _ckpt_header(lambda h: h["spec"].__setitem__("pattern", "SLSLSL")),
        "read",
        CheckpointError,
        "'SLSL' with 3 levels do not fit the checkpoint's robot 'SLSLSL'",
    ),
    (
        "ckpt-other-robot-arrays",
        "checkpoint",
        _ckpt_header(
            lambda h: (
                h["spec"].__setitem__("pattern", "SLS"),
                h["controller"]["params"].__setitem__("pattern", "SLS"),
            )
        ),
        "read",
        CheckpointError,
        "pattern 'SLS'",
    ),
    (
        "ckpt-controller-class",
        "checkpoint",
        _ckpt_header(lambda h: h["controller"].__setitem__("class", "Foo")),
        "read",
        CheckpointError,
        "class='Foo'",
    ),
    (
        "ckpt-controller-params",
        "checkpoint",
        _ckpt_header(lambda h: h["controller"].__setitem__("params", [1])),
        "read",
        CheckpointError,
        r"params=\[1\]",
    ),
    (
        "ckpt-env-options",
        "checkpoint",
        _ckpt_header(_set("env_options", [])),
        "read",
        CheckpointError,
        "env_options",
    ),
    (
        "ckpt-greedy",
        "checkpoint",
        _ckpt_header(_set("greedy", "fast")),
        "read",
        CheckpointError,
        "greedy='fast'",
    ),
    (
        "ckpt-controller-s",
        "checkpoint",
        _ckpt_header(_set("controller_s", -1)),
        "read",
        CheckpointError,
        "controller_s=-1",
    ),
    (
        "ckpt-faults",
        "checkpoint",
        _ckpt_header(_set("faults_at", {"5": ["reverse:9"]})),
        "read",
        CheckpointError,
        "faults_at",
    ),
    (
        "ckpt-interval",
        "checkpoint",
        _ckpt_header(_set("checkpoint_every", 0)),
        "read",
        CheckpointError,
        "checkpoint_every=0",
    ),
    (
        "ckpt-version",
        "checkpoint",
        _ckpt_header(_set("version", 99)),
        "read",
        CheckpointError,
        "version 99",
    ),
    (
        "ckpt-kind",
        "checkpoint",
        _ckpt_header(_set("kind", "x")),
        "read",
        CheckpointError,
        "not a multiped-lite checkpoint",
    ),
    (
        "ckpt-not-json",
        "checkpoint",
        _ckpt_header(text="{oops"),
        "read",
        CheckpointError,
        "not JSON",
    ),
    (
        "ckpt-nan",
        "checkpoint",
        _ckpt_header(text='{"kind": "multiped-lite-checkpoint", "sim_s": NaN}'),
        "read",
        CheckpointError,
        "NaN",
    ),
    (
        "ckpt-nested",
        "checkpoint",
        _ckpt_header(text=_NESTED),
        "read",
        CheckpointError,
        "nested too deeply",
    ),
    (
        "ckpt-state-no-rng",
        "checkpoint",
        _ckpt_state(_drop("rng")),
        "resume",
        CheckpointError,
        "controller.state.*'rng'",
    ),
    (
        "ckpt-state-rng",
        "checkpoint",
        _ckpt_state(_set("rng", {"bit_generator": "MT19937"})),
        "resume",
        CheckpointError,
        "controller.state.*rng",
    ),
    (
        "ckpt-state-other-robot-experience",
        "checkpoint",
        _ckpt_state(lambda s: s["experience"].__setitem__("pattern", "SLSLSL")),
        "resume",
        CheckpointError,
        "'SLSLSL'.*'SLSL'",
    ),
    (
        "ckpt-state-n-records",
        "checkpoint",
        _ckpt_state(lambda s: s["experience"].__setitem__("n_records", 10**12)),
        "resume",
        CheckpointError,
        "n_records=1000000000000",
    ),
    (
        "ckpt-state-variant",
        "checkpoint",
        _ckpt_state(_set("variant", {"type": "S", "members": [9], "phase": [0, 0]})),
        "resume",
        CheckpointError,
        "members=9",
    ),
    (
        "ckpt-params-unknown",
        "checkpoint",
        _ckpt_header(lambda h: h["controller"]["params"].__setitem__("speed", 3)),
        "resume",
        CheckpointError,
        "controller.params.*speed",
    ),
    (
        "ckpt-sim",
        "checkpoint",
        _ckpt_header(_set("sim", "mujoco")),
        "resume",
        CheckpointError,
        "mujoco",
    ),
    # experience files
    (
        "exp-n-records-huge",
        "experience",
        _exp_header(_set("n_records", 10**12)),
        "experience",
        FormatError,
        "n_records=1000000000000",
    ),
    (
        "exp-window",
        "experience",
        _exp_header(_set("window", 10)),
        "experience",
        FormatError,
        "more than window=10",
    ),
    (
        "exp-next-cycle",
        "experience",
        _exp_header(_set("next_cycle", -1)),
        "experience",
        FormatError,
        "next_cycle=-1",
    ),
    (
        "exp-next-cycle-low",
        "experience",
        _exp_header(_set("next_cycle", 1)),
        "experience",
        FormatError,
        "cycle ids",
    ),
    (
        "exp-n-inputs",
        "experience",
        _exp_header(_set("n_inputs", "2")),
        "experience",
        FormatError,
        "n_inputs='2'",
    ),
    (
        "exp-pattern",
        "experience",
        _exp_header(_set("pattern", 5)),
        "experience",
        FormatError,
        "pattern=5",
    ),
    (
        "exp-levels",
        "experience",
        _exp_header(_set("n_levels", 2)),
        "experience",
        FormatError,
        "output value 2 outside 0..1",
    ),
    (
        "exp-neuron",
        "experience",
        _exp_header(_set("pattern", "SL")),
        "experience",
        FormatError,
        "neuron value 3 outside 0..1",
    ),
    (
        "exp-missing",
        "experience",
        _exp_header(_drop("n_records")),
        "experience",
        FormatError,
        "'n_records' is missing",
    ),
    (
        "exp-nan",
        "experience",
        _exp_header(text='{"n_dropped": NaN}'),
        "experience",
        FormatError,
        "NaN",
    ),
    (
        "exp-nested",
        "experience",
        _exp_header(text=_NESTED),
        "experience",
        FormatError,
        "nested too deeply",
    ),
    ("exp-truncated", "experience", _truncate(0.6), "experience", FormatError, "readable"),
    ("exp-flipped", "experience", _flip("reward"), "experience", FormatError, "readable"),
    (
        "exp-forged-size",
        "experience",
        _forged_column,
        "experience",
        FormatError,
        "'tick'.*not what is stored",
    ),
    (
        "exp-reward-inf",
        "experience",
        _exp_column("reward", lambda r: np.where(np.isnan(r), r, np.inf)),
        "experience",
        FormatError,
        "reward=inf",
    ),
    (
        "exp-ticks",
        "experience",
        _exp_column("tick", lambda t: t[::-1].copy()),
        "experience",
        FormatError,
        "ticks out of order",
    ),
    # rules files
    (
        "rules-nan",
        "rules",
        _rules_text('"estimate": ', '"estimate": NaN, "x": '),
        "rules",
        FormatError,
        "NaN",
    ),
    (
        "rules-infinity",
        "rules",
        _rules_text('"support": ', '"support": Infinity, "x": '),
        "rules",
        FormatError,
        "Infinity",
    ),
    (
        "rules-i99",
        "rules",
        _last_rule_premise({"kind": "neuron", "j": 99}),
        "rules",
        FormatError,
        "names module 99, the robot 'SLSLSL' has 6",
    ),
    ("rules-premise-x", "rules", _last_rule_premise("x"), "rules", FormatError, "got 'x'"),
    (
        "rules-input-value",
        "rules",
        _last_rule_premise({"kind": "input", "k": 1, "value": 7}),
        "rules",
        FormatError,
        r"input_1\(i\)=7",
    ),
    (
        "rules-type",
        "rules",
        _last_rule_premise({"kind": "type", "module_type": "Q"}),
        "rules",
        FormatError,
        "type 'Q'",
    ),
    (
        "rules-conclusion",
        "rules",
        _rule(-1, "conclusion", {"kind": "output", "symbol": "left"}),
        "rules",
        FormatError,
        "left",
    ),
    (
        "rules-estimate-text",
        "rules",
        _rule(0, "estimate", "high"),
        "rules",
        FormatError,
        "estimate='high'",
    ),
    ("rules-p-value", "rules", _rule(-1, "p_value", 2), "rules", FormatError, "p_value=2"),
    ("rules-parent", "rules", _rule(-1, "parent", 999), "rules", FormatError, "invalid parent 999"),
    ("rules-id", "rules", _rule(0, "id", "a"), "rules", FormatError, "id='a'"),
    ("rules-n-records", "rules", _rule(0, "n_records", -3), "rules", FormatError, "n_records=-3"),
    (
        "rules-huge-number",
        "rules",
        _rule(0, "estimate", 10**400),
        "rules",
        FormatError,
        r"estimate=100000000000\.\.\. is too large",
    ),
    (
        "rules-levels",
        "rules",
        _rules_doc(lambda d: d["vocabulary"].__setitem__("n_levels", 2.5)),
        "rules",
        FormatError,
        "n_levels=2.5",
    ),
    (
        "rules-nested",
        "rules",
        lambda s, d: d.write_text(_NESTED),
        "rules",
        FormatError,
        "nested too deeply",
    ),
    (
        "rules-list",
        "rules",
        lambda s, d: d.write_text("[]"),
        "rules",
        FormatError,
        "found format 'list'",
    ),
]

LOADERS = {
    "read": read_checkpoint,
    "resume": lambda p: resume(p, progress=False),
    "experience": Experience.load,
    "rules": RuleSet.load,
}


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.mark.parametrize(
    "good_file, build, loader, error, words",
    [c[1:] for c in FILE_CASES],
    ids=[c[0] for c in FILE_CASES],
)
def test_bad_file(good, tmp_path, good_file, build, loader, error, words):
    bad = tmp_path / ("bad" + good[good_file].suffix)
    build(good[good_file], bad)
    before, good_before = _snapshot(tmp_path), _snapshot(good["dir"])
    with pytest.raises(error, match=words) as e:
        LOADERS[loader](bad)
    assert "\n" not in str(e.value), "one line"
    assert _snapshot(tmp_path) == before, "the bad file is left as it was"
    assert _snapshot(good["dir"]) == good_before


# ---------------------------------------------------------------------- data (API) cases
def _exp(pattern="SLSL", n_levels=3, ticks=12, known=True):
    """A small rewarded experience of robot `pattern` (`known`: it says so)."""
    exp = Experience(2, pattern=pattern if known else None, n_levels=n_levels if known else None)
    rng = np.random.default_rng(0)
    for t in range(1, ticks + 1):
        exp.record(t, [t % 2, (t + 1) % 2], rng.integers(0, n_levels, len(pattern)))
        if t % 3 == 0:
            exp.assign_reward(t - 2, t, float(t % 5))
    return exp


def _observe_inf():
    net = _network()
    net.act([0, 0], 1)
    net.observe_cycle(1, 1, float("inf"))


API_CASES = [
    (
        "reward-inf",
        lambda: _exp().assign_reward(1, 12, float("inf")),
        ValueError,
        r"r=inf of the cycle of ticks 1..12",
    ),
    ("reward-nan", lambda: _exp().assign_reward(1, 12, float("nan")), ValueError, "r=nan"),
    ("reward-text", lambda: _exp().assign_reward(1, 2, "1"), TypeError, "r='1'"),
    ("reward-inf-network", _observe_inf, ValueError, "r=inf"),
    (
        "experience-4-into-6-modules",
        lambda: LogicNetwork("SLSLSL").fit(_exp("SLSL")),
        ValueError,
        "robot 'SLSL' with 3 levels; it does not fit a network of robot 'SLSLSL'",
    ),
    (
        "experience-2-into-3-levels",
        lambda: SPISearch(Vocabulary("SLSL", 3)).fit(_exp("SLSL", n_levels=2)),
        ValueError,
        "'SLSL' with 2 levels; it does not fit a search of robot 'SLSL' with 3 levels",
    ),
    (
        "plain-experience-neuron-range",
        lambda: SPISearch(Vocabulary("SL", 3)).fit(_exp(known=False)),
        ValueError,
        "neuron index 3, outside 0..1",
    ),
    (
        "rules-of-another-robot",
        lambda: LogicNeuron(0, Vocabulary("SLSL", 2, (2, 2)), _rules6()),
        ValueError,
        "'SLSLSL'.*'SLSL'",
    ),
    (
        "record-6-into-4",
        lambda: _exp().record(99, [0, 0], [0] * 6),
        ValueError,
        "6 outputs at tick 99",
    ),
    ("window-float", lambda: Experience(2, window=2.5), TypeError, "window=2.5"),
    ("n-inputs-zero", lambda: Experience(0), ValueError, "n_inputs=0"),
    ("fit-not-experience", lambda: SPISearch(Vocabulary("SL")).fit([1, 2]), TypeError, "list"),
]


def _rules6():
    exp = planted_experience(200, random_state=0)
    return SPISearch(Vocabulary("SLSLSL", 2, (2, 2))).fit(exp).rules_


@pytest.mark.parametrize(
    "call, error, words", [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES]
)
def test_bad_data(call, error, words):
    with pytest.raises(error, match=words):
        call()


# ---------------------------------------------------------------------- failing saves
def test_a_failing_rules_save_leaves_the_good_file(good, tmp_path):
    path = tmp_path / "rules.json"
    path.write_bytes(good["rules"].read_bytes())
    rules = RuleSet.load(path)
    rules[1].estimate = float("nan")
    before = _snapshot(tmp_path)
    with pytest.raises(ValueError, match="rule #1: estimate=nan is not a finite number"):
        rules.save(path)
    assert _snapshot(tmp_path) == before, "the good file is intact, no temporary remains"


def test_a_failing_experience_save_leaves_the_good_file(good, tmp_path, monkeypatch):
    path = tmp_path / "exp.npz"
    path.write_bytes(good["experience"].read_bytes())
    exp = Experience.load(path)
    before = _snapshot(tmp_path)

    def broken(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        exp.save(path)
    assert _snapshot(tmp_path) == before


def test_saves_clean_the_temporaries_of_killed_writers(good, tmp_path):
    path = tmp_path / "rules.json"
    stale = tmp_path / ".rules.json.999999999.tmp"
    stale.write_text("half")
    RuleSet.load(good["rules"]).save(path)
    assert not stale.exists() and RuleSet.load(path).same_as(RuleSet.load(good["rules"]))


# ---------------------------------------------------------------------- valid input works
def test_good_files_still_load_and_resume_bitwise(good):
    header, arrays = read_checkpoint(good["checkpoint"])
    assert header["tick"] == SAVED_AT and len(arrays["obs"]) == SAVED_AT
    res, whole = resume(good["checkpoint"], progress=False), good["whole"]
    for k in ("obs", "actions", "progress_m", "forward_m"):
        assert np.array_equal(getattr(res, k), getattr(whole, k)), k
    exp = Experience.load(good["experience"])
    assert (exp.pattern, exp.n_levels) == ("SLSL", 3) and len(exp) > 0
    assert RuleSet.load(good["rules"]).vocabulary.pattern == "SLSLSL"


def test_an_experience_file_without_robot_still_loads(good, tmp_path):
    """Files written before experience carried the robot: version 1 without the fields."""
    old = tmp_path / "old.npz"
    _exp_header(lambda h: (h.pop("pattern"), h.pop("n_levels")))(good["experience"], old)
    exp = Experience.load(old)
    assert exp.pattern is None and exp.equals(Experience.load(old))
    assert LogicNetwork("SLSL").fit(exp).rules_ is not None  # plain data fits any robot


def test_plain_experience_still_fits(tmp_path):
    exp = _exp(known=False)
    exp.save(tmp_path / "plain.npz")
    back = Experience.load(tmp_path / "plain.npz")
    assert back.equals(exp) and back.pattern is None
    assert SPISearch(Vocabulary("SLSL", 3)).fit(back).rules_ is not None
    assert sorted(os.listdir(tmp_path)) == ["plain.npz"]
