"""The hill-climbing baseline: fair comparisons, determinism, checkpoints, bad parameters."""

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.hillclimb import HillClimb
from multiped_lite.checkpoint import resume
from multiped_lite.train import train

SPEC = RobotSpec(pattern="SLSL")


class _Watched(HillClimb):
    """Records every comparison: (trial progress, incumbent progress, adopted)."""

    def observe_step(self, obs, reward, info):
        before = (self.trial_ is not None, self.value_, self.n_adopted_, self._left)
        on_trial, value, adopted, left = before
        measured = self._stage == "measure" and left == 1
        super().observe_step(obs, reward, info)
        if measured and on_trial:
            self.log.append((self._sum, value, self.n_adopted_ > adopted))


def test_a_trial_is_kept_only_when_it_walks_further():
    hc = _Watched("SLSL", random_state=1)
    hc.log = []
    train(make_env("lite", spec=SPEC), hc, 400, seed=1, eval_every=0)
    assert hc.n_trials_ >= 400 // (2 * (hc.settle + hc.measure)) and hc.log
    for trial, incumbent, adopted in hc.log:
        assert adopted == (trial > incumbent + 1e-12 or trial == incumbent == 0.0)
    assert 0 < hc.n_adopted_ < hc.n_trials_


def test_hill_climbing_walks_forward_and_is_deterministic():
    runs = [
        train(make_env("lite", spec=SPEC), HillClimb("SLSL", random_state=3), 600, eval_every=300)
        for _ in range(2)
    ]
    assert np.array_equal(runs[0].actions, runs[1].actions) and runs[0].greedy == runs[1].greedy
    assert runs[0].greedy[-1][1] > 0.02, runs[0].greedy


def test_greedy_plays_the_incumbent_not_the_trial():
    hc = HillClimb("SLSL", random_state=0)
    train(make_env("lite", spec=SPEC), hc, 50, eval_every=0)
    for x in [(0, 0), (1, 2), (2, 1)]:
        assert np.array_equal(hc.greedy_action(x), hc.table_[x])


def test_resume_is_bitwise_the_uninterrupted_run(tmp_path):
    path = tmp_path / "hc.npz"
    whole = train(make_env("lite", spec=SPEC), HillClimb("SLSL", random_state=5), 130, seed=2)
    train(
        make_env("lite", spec=SPEC),
        HillClimb("SLSL", random_state=5),
        130,
        seed=2,
        checkpoint_path=path,
        checkpoint_every=55,
    )
    again = resume(path)
    assert np.array_equal(again.actions, whole.actions) and again.greedy == whole.greedy


@pytest.mark.parametrize(
    "kw, match",
    [({"measure": 0}, "measure"), ({"settle": -1}, "settle"), ({"p_type": 1.5}, "p_type")],
)
def test_bad_parameters_are_named(kw, match):
    with pytest.raises(ValueError, match=match):
        HillClimb(**kw)
