"""The network on its configuration: one LearnerConfig, the flat option form, the parts
(exploration, separation), removed options, and states saved before the split."""

import json
from pathlib import Path

import numpy as np
import pytest

from multiped_lite.logic import LearnerConfig
from multiped_lite.logic.exploration import GaitVariants, PerNeuron, PerType
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.options import REMOVED_OPTIONS, SeparationConfig
from multiped_lite.logic.separation import Separation
from multiped_lite.logic.toys import SyncToy

DATA = Path(__file__).parent / "data"


def test_options_and_config_are_one_thing():
    cfg = LearnerConfig().replace(exploration="type", alpha=0.1)
    a = LogicNetwork("SL", 3, config=cfg, random_state=0)
    b = LogicNetwork("SL", 3, exploration="type", alpha=0.1, random_state=0)
    assert a.config == b.config == cfg and a.get_params() == b.get_params()
    c = LogicNetwork("SL", 3, config=cfg, alpha=0.2)  # options change the config
    assert c.config.search.alpha == 0.2 and c.config.exploration.scheme == "type"
    assert c.search_.alpha == 0.2
    params = json.loads(json.dumps(b.get_params()))
    assert set(params) == {"pattern", "n_levels", "input_sizes", "random_state", *cfg.options()}
    twin = LogicNetwork(**params)
    assert twin.config == b.config and twin.get_params() == b.get_params()


@pytest.mark.parametrize(
    "scheme, cls", [("neuron", PerNeuron), ("type", PerType), ("gait", GaitVariants)]
)
def test_each_exploration_scheme_is_a_strategy(scheme, cls):
    net = LogicNetwork("SLS", exploration=scheme, epsilon=1.0, random_state=2)
    assert type(net.exploration_) is cls
    acts = np.array([net.act((t % 3, (t - 1) % 3), t) for t in range(1, 60)])
    same = np.mean(acts[:, 0] == acts[:, 2])  # the two S modules
    assert same == 1.0 if scheme != "neuron" else same < 0.8
    assert all(d.reason in ("explore", "no rule") for d in net.decisions_)


def test_removed_options_load_at_their_old_defaults_only():
    old = {"gait_mode": "phase", "variant_order": "random", "variant_credit": "all"}
    old |= {"decide_on": "estimate", "clock_group": False, "recent_records": 24}
    assert set(old) == set(REMOVED_OPTIONS)
    net = LogicNetwork("SL", random_state=0, **old)
    assert net.config == LearnerConfig() and not set(old) & set(net.get_params())
    for name, value in [
        ("gait_mode", "cycle"),
        ("variant_order", "sweep"),
        ("variant_credit", "variant"),
        ("decide_on", "recent"),
        ("clock_group", True),
    ]:
        with pytest.raises(ValueError, match=rf"{name}=.*was removed.*docs/learner\.md"):
            LogicNetwork("SL", **{name: value})


def _legacy(name):
    """Parameters, state and continuation written by the network of commit 501dbba (before
    issue 14's split) on a toy: the ``kit`` one mid-separation with a held gait variant."""
    doc = json.loads((DATA / f"legacy_{name}.json").read_text())
    with np.load(DATA / f"legacy_{name}.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return doc, arrays


def _continue(net, doc):
    """Drive on from the saved tick as the run that wrote the state did (a toy whose
    module 4 misses its commands over the ticks ``doc["broken"]``)."""
    env = SyncToy(random_state=doc["params"]["random_state"])
    env.tick = doc["tick"]
    env.rng.bit_generator.state = doc["env_rng"]
    lo, hi = doc["broken"] or (0, 0)
    obs, acts = np.array(doc["obs"]), []
    for t in range(doc["tick"] + 1, doc["end"] + 1):
        a = net.act(obs, t)
        acts.append(a.tolist())
        obs, r, _, _, info = env.step(a)
        levels = a.copy()
        if lo <= t < hi:
            levels[3] = (levels[3] + 1) % 3
        info["levels"] = levels
        net.observe_step(obs, r, info)
        if info["cycle"]:
            net.observe_cycle(**info["cycle"])
    return acts


@pytest.mark.parametrize("name", ["kit", "paper"])
def test_a_state_saved_before_the_split_continues_bitwise(name, same_numbers):
    """Parameters and state written by the network before issue 14 (with the removed
    options at their defaults, a held variant, a module kept apart that later rejoins)."""
    doc, arrays = _legacy(name)
    assert "gait_mode" in doc["params"] and "variant_queue" in doc["state"]
    net = LogicNetwork(**doc["params"])
    net.load_state_dict(doc["state"], arrays)
    assert _continue(net, doc) == doc["actions_after"]
    same_numbers(net.rules_.to_dict()["rules"], doc["rules_after"])  # (p: last bits)
    assert net.separated_ == doc["separated_after"] and net.rejoined_ == doc["rejoined_after"]


def test_a_state_is_a_snapshot():
    doc, arrays = _legacy("kit")
    net = LogicNetwork(**doc["params"])
    net.load_state_dict(doc["state"], arrays)
    state, arrays = net.state_dict()
    text, saved = json.dumps(state), {k: a.copy() for k, a in arrays.items()}
    _continue(net, doc)  # (module 4 rejoins, rules come and go, cycles get rewards)
    assert json.dumps(state) == text
    assert all(np.array_equal(arrays[k], a, equal_nan=True) for k, a in saved.items())
    assert json.dumps(net.state_dict()[0]) != text


@pytest.mark.parametrize(
    "field, value, option",
    [
        ("variant_queue", [["S", [0, 2, 4], [1], 0]], "variant_order='sweep'"),
        ("tick_var", [[151, [0, 2]]], "variant_credit='variant'"),
        ("variant", {"type": "S", "table": [[0] * 6], "pos": 0, "ticks": 4}, "gait_mode"),
    ],
)
def test_a_state_made_by_a_removed_option_is_refused(field, value, option):
    doc, arrays = _legacy("kit")
    net = LogicNetwork(**doc["params"])
    before = net.rng_.bit_generator.state
    with pytest.raises(ValueError, match=rf"{option}.*was removed"):
        net.load_state_dict({**doc["state"], field: value}, arrays)
    assert net.rng_.bit_generator.state == before and len(net.experience_) == 0


def test_separation_keeps_apart_and_rejoins():
    sep = Separation(SeparationConfig("mismatch", mismatch_window=4, mismatch_rate=0.5), 3)
    sent = [[0, 1, 2], [1, 2, 0], [2, 0, 1], [0, 1, 2]]
    for t, s in enumerate(sent[:2], 1):  # module 2 misses twice: half of the window
        leave, back = sep.observe(s, [s[0], 9, s[2]], t)
    assert leave == [(1, 1)] and back == []
    assert sep.keep_apart(1, 1) and not sep.keep_apart(1, 1) and sep.apart == (1,)
    assert sep.groups("SLS") == ["S", "module 2", "S"]
    for t, s in enumerate(sent, 3):  # it follows again for a whole window
        leave, back = sep.observe(s, s, t)
    assert leave == [] and back == [(1, 3)]
    assert sep.rejoin(1, 3) and sep.apart == () and sep.rejoined == [[1, 1, 3]]
    with pytest.raises(ValueError, match=r"info\['levels'\] has 2 modules, the network 3"):
        sep.observe([0, 0, 0], [0, 0], 9)


def _cycles(net, rewards, ticks_per_cycle=2, t=0):
    """Close one cycle per reward, each of `ticks_per_cycle` ticks at the inputs (0, 0),
    the first after tick `t`."""
    for r in rewards:
        first = t + 1
        for _ in range(ticks_per_cycle):
            t += 1
            net.act([0, 0], t)
        net.observe_cycle(first, t, r)


def test_reward_baseline_rewards_records_above_the_moving_average():
    net = LogicNetwork("SL", reward_baseline=0.5, random_state=0)
    _cycles(net, [0.02, 0.04, 0.01, 0.03])
    cols = net.experience_.columns(rewarded_only=True)
    per_tick = cols["reward"][:: net.n_neurons]  # one reward per tick, shared by the neurons
    # first cycle 0; then r minus the average so far: 0.04 - 0.02, 0.01 - 0.03, 0.03 - 0.02
    want = np.repeat([0.0, 0.02, -0.02, 0.01], 2)
    assert per_tick == pytest.approx(want)
    assert net.baseline_ == pytest.approx(0.025)
    plain = LogicNetwork("SL", random_state=0)
    _cycles(plain, [0.02, 0.04, 0.01, 0.03])
    raw = plain.experience_.columns(rewarded_only=True)["reward"][:: plain.n_neurons]
    assert raw == pytest.approx(np.repeat([0.02, 0.04, 0.01, 0.03], 2)) and plain.baseline_ is None


def test_reward_baseline_is_saved_and_checked():
    net = LogicNetwork("SL", reward_baseline=0.2, random_state=3)
    _cycles(net, [0.02, 0.05, 0.01])
    state, arrays = net.state_dict()
    assert state["baseline"] == net.baseline_
    twin = LogicNetwork(**net.get_params())
    twin.load_state_dict(json.loads(json.dumps(state)), arrays)
    _cycles(net, [0.03, 0.04], t=6)
    _cycles(twin, [0.03, 0.04], t=6)
    assert twin.baseline_ == net.baseline_
    assert twin.experience_.equals(net.experience_)
    for bad, error in (("x", TypeError), (float("nan"), ValueError)):
        fresh = LogicNetwork(**net.get_params())
        with pytest.raises(error, match="state baseline"):
            fresh.load_state_dict({**state, "baseline": bad}, arrays)
    for bad in (0, 1.5, -0.1, True):
        with pytest.raises((TypeError, ValueError), match="reward_baseline"):
            LogicNetwork("SL", reward_baseline=bad)
