"""multiped-lite: logical-probabilistic adaptive control of a modular multiped robot.

The environment is registered with gymnasium on both models, so that
``gymnasium.make("MultipedLite-v0")`` (lite, 2.5D) and ``gymnasium.make("MultipedBullet-v0")``
(PyBullet, 3D) work after ``import multiped_lite`` — or without it, as
``gymnasium.make("multiped_lite:MultipedLite-v0")``. Keyword arguments of `make` go to
`multiped_lite.env.MultipedEnv` (``spec=RobotSpec(...)``, the reward options, ``faults``).

>>> import multiped_lite as ml
>>> ml.RobotSpec().pattern
'SLSLSL'
>>> import gymnasium
>>> env = gymnasium.make("MultipedLite-v0", max_ticks=8)
>>> env.unwrapped.sim_name, env.spec.max_episode_steps
('lite', None)
"""

import gymnasium as _gymnasium

from multiped_lite.robot import RobotSpec

__all__ = ["RobotSpec", "make_env", "ENV_IDS"]
__version__ = "0.1.0"

ENV_IDS = {"lite": "MultipedLite-v0", "bullet": "MultipedBullet-v0"}
"""The gymnasium ids of the environment on each model."""

for _sim, _id in ENV_IDS.items():
    if _id not in _gymnasium.registry:
        _gymnasium.register(
            id=_id,
            entry_point="multiped_lite.env:MultipedEnv",
            kwargs={"sim": _sim},
            disable_env_checker=True,  # checked by the tests (check_env on both models)
        )


def make_env(*args, **kwargs):
    """The multiped gymnasium environment (see `multiped_lite.env.make_env`)."""
    from multiped_lite.env import make_env as _make_env

    return _make_env(*args, **kwargs)
