"""PPO (stable-baselines3) as an online baseline: a standard deep-RL learner on the same env.

The policy is stable-baselines3's ``MlpPolicy`` (actor-critic MLP) over the env's own
observation, the shared input ``(level_now, level_prev)`` of module 1 (one-hot), with one
categorical output per module (the env's ``MultiDiscrete`` action). It learns from the
env's dense reward (forward progress per tick), not from the paper's cycle reward.

SB3 normally drives the env itself (``PPO.learn``); here the kit's training loop does
(`multiped_lite.train`, like every other online baseline), so the controller collects the
rollout itself: ``act`` samples the policy, ``observe_step`` adds the tick to SB3's
``RolloutBuffer``, and every ``n_steps`` ticks the buffer gets its GAE returns
(bootstrapped from the value of the next input: the task never ends) and SB3's own
``PPO.train`` runs the clipped-surrogate update. Every tick counts toward the budget; the
greedy policy (``greedy_action``: the most probable level of each module, SB3's
``deterministic=True``) is measured by `train` like the other learners'.

The input takes only ``n_levels**2`` values, so after each update the policy is computed
once for all of them (probabilities, log-probabilities, values) and the ticks between
updates read that table: the same policy, without one network call per tick.

Determinism: the network is initialised from ``torch.manual_seed(random_state)``, actions
are drawn from the learner's own numpy generator, and SB3's minibatch shuffling (the
global ``np.random``) runs on the learner's own state, the caller's global random state
restored after; torch runs single-threaded (``torch.set_num_threads(1)``, for the whole
process: one thread gives the same floating-point sums every run). The same seed gives the
same run, bitwise, in one process and across processes. Needs the optional extra:
``pip install '.[rl]'``.
"""

from __future__ import annotations

import contextlib
import random

import numpy as np

from multiped_lite.baselines.simple import check_fraction, check_learner, check_positive
from multiped_lite.limits import MAX_TICKS, check_int

__all__ = ["RL_EXTRA", "PPOLearner", "require_rl"]

RL_EXTRA = "pip install 'multiped-lite[rl]' (from a checkout: pip install '.[rl]')"
"""How to install what the PPO baseline needs (stable-baselines3 and a CPU torch)."""


def require_rl(what: str = "the PPO baseline"):
    """``(stable_baselines3, torch)``, or an ImportError naming the extra that installs them."""
    try:
        import stable_baselines3
        import torch
    except ImportError as e:
        raise ImportError(
            f"{what} needs stable-baselines3 and torch, which are not installed ({e}): {RL_EXTRA}"
        ) from None
    return stable_baselines3, torch


def _spaces_env(pattern: str, n_levels: int):
    """A gymnasium env that has only the spaces of the robot's env (SB3 builds its model
    from an env; the kit's training loop steps the real one)."""
    import gymnasium as gym
    from gymnasium import spaces

    class _Spaces(gym.Env):
        observation_space = spaces.MultiDiscrete(np.array([n_levels, n_levels], dtype=np.int64))
        action_space = spaces.MultiDiscrete(np.full(len(pattern), n_levels, dtype=np.int64))

        def reset(self, *, seed=None, options=None):  # pragma: no cover - never stepped
            raise RuntimeError("the PPO baseline's model env is never stepped")

        def step(self, action):  # pragma: no cover - never stepped
            raise RuntimeError("the PPO baseline's model env is never stepped")

    return _Spaces()


class PPOLearner:
    """Online PPO controller (``act`` / ``observe_step`` / ``greedy_action``).

    Parameters
    ----------
    pattern, n_levels : the robot (module types, output levels).
    n_steps : ticks per rollout (one PPO update after each).
    batch_size, n_epochs, learning_rate, gamma, gae_lambda, clip_range, ent_coef, vf_coef :
        SB3's PPO settings (its defaults but ``n_steps=256`` and ``ent_coef=0.01``, the
        settings issue 17 measured).
    reward_scale : the dense progress (m per tick) is multiplied by this before learning.
    net_arch : hidden layer sizes of the policy and value MLPs (SB3's default 64, 64).
    random_state : seed (network initialisation, actions, minibatches); None: fresh entropy.
    """

    def __init__(
        self,
        pattern: str = "SLSLSL",
        n_levels: int = 3,
        *,
        n_steps: int = 256,
        batch_size: int = 64,
        n_epochs: int = 10,
        learning_rate: float = 3e-4,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
        clip_range: float = 0.2,
        ent_coef: float = 0.01,
        vf_coef: float = 0.5,
        reward_scale: float = 1.0,
        net_arch: tuple[int, ...] | list[int] = (64, 64),
        random_state: int | None = None,
    ) -> None:
        check_learner(pattern, n_levels, random_state)
        check_int(n_steps, "n_steps", 2, MAX_TICKS)
        check_int(batch_size, "batch_size", 2, n_steps)
        check_int(n_epochs, "n_epochs", 1, 1000)
        check_positive(learning_rate, "learning_rate")
        check_fraction(gamma, "gamma")
        check_fraction(gae_lambda, "gae_lambda")
        check_positive(clip_range, "clip_range")
        check_fraction(ent_coef, "ent_coef")
        check_positive(vf_coef, "vf_coef")
        check_positive(reward_scale, "reward_scale")
        if isinstance(net_arch, str) or not isinstance(net_arch, list | tuple) or not net_arch:
            raise ValueError(f"net_arch={net_arch!r} must be a non-empty list of layer sizes")
        for w in net_arch:
            check_int(w, "net_arch layer size", 1, 4096)
        self.pattern, self.n_levels = pattern, n_levels
        self.n_steps, self.batch_size, self.n_epochs = n_steps, batch_size, n_epochs
        self.learning_rate, self.gamma, self.gae_lambda = learning_rate, gamma, gae_lambda
        self.clip_range, self.ent_coef, self.vf_coef = clip_range, ent_coef, vf_coef
        self.reward_scale = reward_scale
        self.net_arch = [int(w) for w in net_arch]
        self.random_state = random_state
        self.reset()

    def reset(self) -> PPOLearner:
        """A fresh, untrained network and empty rollout (the same for the same seed)."""
        _, torch = require_rl()
        from stable_baselines3 import PPO
        from stable_baselines3.common.logger import Logger

        torch.set_num_threads(1)
        seed = self.random_state
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0] % 2**31)
        self.seed_ = seed
        self.rng_ = np.random.default_rng(seed)  # actions
        self._np_state = np.random.RandomState(seed).get_state()  # SB3's minibatch order
        self._torch_state = None
        self._py_state = random.Random(seed).getstate()
        with self._own_random_state(torch, seed):
            self.model_ = PPO(
                "MlpPolicy",
                _spaces_env(self.pattern, self.n_levels),
                n_steps=self.n_steps,
                batch_size=self.batch_size,
                n_epochs=self.n_epochs,
                learning_rate=self.learning_rate,
                gamma=self.gamma,
                gae_lambda=self.gae_lambda,
                clip_range=self.clip_range,
                ent_coef=self.ent_coef,
                vf_coef=self.vf_coef,
                policy_kwargs={"net_arch": list(self.net_arch)},
                device="cpu",
                seed=None,  # (SB3 would seed the global generators: ours are set above)
                verbose=0,
            )
        self.model_.set_logger(Logger(folder=None, output_formats=[]))
        self.n_updates_ = 0
        self._start = True  # the next tick added follows a reset (SB3's episode start)
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # (input, action) of this tick
        self._tabulate()
        return self

    @contextlib.contextmanager
    def _own_random_state(self, torch, manual_seed: int | None = None):
        """Run with the learner's own global random states (numpy, random, torch), the
        caller's restored after; the learner's kept for the next time."""
        saved = np.random.get_state(), random.getstate(), torch.get_rng_state()  # noqa: NPY002 (SB3 shuffles with it)
        try:
            np.random.set_state(self._np_state)  # noqa: NPY002
            random.setstate(self._py_state)
            if manual_seed is not None:
                torch.manual_seed(manual_seed)
            elif self._torch_state is not None:
                torch.set_rng_state(self._torch_state)
            yield
        finally:
            self._np_state, self._py_state = np.random.get_state(), random.getstate()  # noqa: NPY002
            self._torch_state = torch.get_rng_state()
            np.random.set_state(saved[0])  # noqa: NPY002
            random.setstate(saved[1])
            torch.set_rng_state(saved[2])

    def _tabulate(self) -> None:
        """The policy and value of every input, computed once per update."""
        import torch

        k = self.n_levels
        grid = np.array([(a, b) for a in range(k) for b in range(k)], dtype=np.int64)
        policy = self.model_.policy
        policy.set_training_mode(False)
        with torch.no_grad():
            obs = torch.as_tensor(grid)
            dist = policy.get_distribution(obs)
            logp = torch.stack([d.logits for d in dist.distribution], dim=1)  # (k*k, n, k)
            self._values = policy.predict_values(obs).flatten()  # (k*k,)
        self._logp_np = logp.numpy()
        self._values_np = self._values.numpy()
        p = logp.exp().numpy().astype(np.float64)
        self._cdf = np.cumsum(p, axis=2)
        self._greedy = logp.numpy().argmax(axis=2).astype(np.int64)  # (k*k, n)

    def _state(self, obs) -> int:
        return int(obs[0]) * self.n_levels + int(obs[1])

    def act(self, obs, tick: int) -> np.ndarray:
        """A level per module sampled from the current policy."""
        s = self._state(obs)
        u = self.rng_.random(len(self.pattern))
        cdf = self._cdf[s]
        a = np.minimum((u[:, None] >= cdf).sum(axis=1), self.n_levels - 1).astype(np.int64)
        self._last = (np.array([int(obs[0]), int(obs[1])], dtype=np.int64), a)
        return a.copy()

    def greedy_action(self, obs) -> np.ndarray:
        """The most probable level of every module (SB3's ``deterministic=True``)."""
        return self._greedy[self._state(obs)].copy()

    def observe_step(self, obs, reward: float, info: dict) -> None:
        """After `env.step`: add the tick to the rollout; update when it is full."""
        if self._last is None:
            return
        x, a = self._last
        self._last = None
        s = self._state(x)
        buf = self.model_.rollout_buffer
        i = buf.pos  # (what RolloutBuffer.add stores, without a tensor per tick)
        buf.observations[i, 0] = x
        buf.actions[i, 0] = a
        buf.rewards[i, 0] = float(reward) * self.reward_scale
        buf.episode_starts[i, 0] = float(self._start)
        buf.values[i, 0] = self._values_np[s]
        buf.log_probs[i, 0] = self._logp_np[s, np.arange(len(a)), a].sum(dtype=np.float32)
        buf.pos += 1
        buf.full = buf.pos == buf.buffer_size
        self._start = False
        if buf.full:
            import torch

            last = self._values[self._state(obs)].reshape(1)
            buf.compute_returns_and_advantage(last_values=last, dones=np.array([False]))
            with self._own_random_state(torch):
                self.model_.train()
            self.n_updates_ += 1
            buf.reset()
            self._tabulate()

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info) -> None:
        pass  # it learns from the dense progress, not the cycle reward

    def get_params(self) -> dict:
        keys = ["pattern", "n_levels", "n_steps", "batch_size", "n_epochs", "learning_rate"]
        keys += ["gamma", "gae_lambda", "clip_range", "ent_coef", "vf_coef", "reward_scale"]
        keys += ["net_arch", "random_state"]
        return {k: getattr(self, k) for k in keys}

    def __repr__(self) -> str:
        return (
            f"PPOLearner(n_steps={self.n_steps}, ent_coef={self.ent_coef}, "
            f"{self.n_updates_} updates)"
        )
