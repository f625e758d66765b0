"""multiped-lite: logical-probabilistic adaptive control of a modular multiped robot.

>>> import multiped_lite as ml
>>> ml.RobotSpec().pattern
'SLSLSL'
"""

from multiped_lite.robot import RobotSpec

__all__ = ["RobotSpec", "make_env"]
__version__ = "0.1.0"


def make_env(*args, **kwargs):
    """The multiped gymnasium environment (see `multiped_lite.env.make_env`)."""
    from multiped_lite.env import make_env as _make_env

    return _make_env(*args, **kwargs)
