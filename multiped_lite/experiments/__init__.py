"""The kit's experiments, all run from one configuration (:class:`multiped_lite.config.Experiment`):

* :func:`reproduce` ``(experiment)`` — the paper's experiment on one robot (`reproduction`);
* :func:`adapt` ``(experiment)`` — a fault during the run (the experiment's fault schedule),
  recovery and the rules after it; `run_method`, the same protocol for the baselines
  (`adaptation`); both return a :class:`RunResult` (summary, network, training run);
* :func:`run_benchmark` ``(plan)`` — methods × seeds × robots under one tick budget, a
  :class:`BenchmarkPlan` (`plan`, `benchmark`).

They share :func:`build` (the env and the learner of an experiment; nothing else makes
them), :func:`train_run`, one summary type (:class:`Summary`, saved with its ``"config"``),
one artefact writer (`artefacts.Artefacts`) and one way to fan runs out
(:func:`fanout.executor`: local processes, or a Dask cluster with ``cluster=ADDRESS``).

>>> from multiped_lite.config import KIT
>>> env, net = build(KIT)
>>> net.pattern, env.unwrapped.sim_name
('SLSLSL', 'lite')
"""

from .adaptation import adapt, run_method
from .artefacts import Artefacts
from .benchmark import run_benchmark, run_one
from .core import RunResult, Summary, build, train_run
from .fanout import executor
from .plan import BenchmarkPlan
from .reproduction import reproduce

__all__ = [
    "Artefacts",
    "BenchmarkPlan",
    "RunResult",
    "Summary",
    "adapt",
    "build",
    "executor",
    "reproduce",
    "run_benchmark",
    "run_method",
    "run_one",
    "train_run",
]
