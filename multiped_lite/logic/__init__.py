"""The logical-probabilistic learner of the paper: predicates, experience, rules, SPI search,
logic neurons and the network (independent of the simulators).

Typical use::

    from multiped_lite.logic import LogicNetwork
    net = LogicNetwork("SLSLSL", n_levels=3, random_state=0)
    a = net.act(obs, tick)                      # decide and record the experience
    net.observe_step(obs, r, info)              # after env.step: the modules' measured levels
    net.observe_cycle(first_tick, last_tick, r)  # reward a closed step cycle, update rules
    print(net.rules_)                           # the specialization tree
    print(net.explain())                        # which rule decided for each module
"""

from .experience import Experience
from .formats import FormatError
from .network import LogicNetwork
from .neuron import Decision, LogicNeuron
from .options import LearnerConfig
from .predicates import (
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    TypePredicate,
    Vocabulary,
)
from .rules import Rule, RuleSet
from .spi import SPISearch

__all__ = [
    "Decision",
    "Experience",
    "FormatError",
    "InputPredicate",
    "LearnerConfig",
    "LogicNetwork",
    "LogicNeuron",
    "NeuronPredicate",
    "OutputPredicate",
    "Rule",
    "RuleSet",
    "SPISearch",
    "TypePredicate",
    "Vocabulary",
]
