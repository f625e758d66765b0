"""Research probe (issue 17), not part of the kit: gait variants by module 1's type *without*
module 1, module 1 kept apart from the start, or a neuron's own records vetoing a shared rule.

    python benchmarks/probes/variant_groups.py MODE SEEDS [--sim lite] [--reward-baseline 0.1|none]
        [--ticks 1500]

MODE ``kit``: the kit's learner; ``rest``: half of the variants that module 1's type would play
are played by that type without module 1 (the module whose motion is every neuron's input);
``apart``: module 1 is kept apart from its type from tick 0 (its own exploration group and
rules, `LogicNetwork.separate`); ``veto``: where a shared (general or type) rule decides an
output for a neuron and the neuron's own rewarded records of that input and output (at least
``--veto-min``) earn less on average, the neuron uses its own mean; ``rest-veto``: both.
``benchmarks/landscape.py`` shows why: from the gait `000000/222222/202020` only the S
modules other than module 1, changing together, reach the best type-shared gait. The probe
patches `GaitVariants._players`, `LogicNetwork._set_rules` and `LogicNeuron.greedy` (private
or internal) and may break when they change. Prints one JSON line per seed (fraction of the
shipped oracle, the module rules deciding the final greedy gait) and the median. Results:
docs/learner.md, "Where the learner freezes".
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from multiped_lite import RobotSpec
from multiped_lite.baselines.oracle import oracle
from multiped_lite.config import KIT
from multiped_lite.experiments.core import build, deciding_rules, env_of, greedy_speed, train_run
from multiped_lite.logic import exploration

_players = exploration.GaitVariants._players


def _rest_players(self, groups, rng):
    """As the kit, but half of module 1's group's variants leave module 1 out."""
    label, members = _players(self, groups, rng)
    if 0 in members and len(members) > 1 and rng.random() < 0.5:
        return f"{label} without module 1", [m for m in members if m != 0]
    return label, members


def _clock_players(self, groups, rng):
    """Module 1 (the clock) never plays a variant with its type: its type's variants are
    played by the others, or (a third of them) by module 1 alone."""
    label, members = _players(self, groups, rng)
    if 0 in members and len(members) > 1:
        if rng.random() < 1 / 3:
            return "module 1", [0]
        return f"{label} without module 1", [m for m in members if m != 0]
    return label, members


def _install_veto(min_records: int) -> None:
    """A neuron's own records veto a shared rule: where the rule deciding a level is not
    specific to the neuron and the neuron's own rewarded records of that (input, level) are
    at least `min_records` with a lower mean, that mean is the level's value for it."""
    from multiped_lite.logic import network as nw
    from multiped_lite.logic import neuron as nu

    set_rules = nw.LogicNetwork._set_rules

    def _set_rules(self, rules, tick):
        set_rules(self, rules, tick)
        exp = self.experience_
        c = exp.columns(rewarded_only=True)
        L, n = self.vocabulary_.n_levels, self.vocabulary_.n_neurons
        x = c["inputs"].astype(np.int64)
        key = ((x[:, 0] * L + x[:, 1]) * n + c["neuron"]) * L + c["output"]
        size = L * L * n * L
        cnt = np.bincount(key, minlength=size)
        tot = np.bincount(key, weights=c["reward"], minlength=size)
        for neu in self.neurons_:
            neu._own = (cnt, tot, L, n, min_records)

    greedy = nu.LogicNeuron.greedy

    def _greedy(self, inputs, default_level=0):
        d = greedy(self, inputs, default_level)
        own = getattr(self, "_own", None)
        if own is None or d.reason != "rule":
            return d
        cnt, tot, L, n, m = own
        x = tuple(int(v) for v in inputs)
        vals, rules = self._index.values(self.index, x)
        vals = vals.copy()
        for lv in range(L):
            r = rules[lv]
            if r is None or r.scope.startswith("module"):
                continue
            k = ((x[0] * L + x[1]) * n + self.index) * L + lv
            if cnt[k] >= m and tot[k] / cnt[k] < vals[lv]:
                vals[lv] = tot[k] / cnt[k]
        ok = [v for v in vals if v == v]
        if not ok:
            return d
        lv = int(np.nanargmax(vals))
        if lv == d.level:
            return d
        sym = self.vocabulary.symbol(self.index, lv)
        d = nu.Decision(self.index, x, lv, sym, rules[lv], tuple(vals.tolist()), "rule")
        self._greedy_cache[(x, default_level)] = d
        return d

    nw.LogicNetwork._set_rules = _set_rules
    nu.LogicNeuron.greedy = _greedy


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("kit", "rest", "apart", "veto", "rest-veto", "clock"))
    ap.add_argument("--veto-min", type=int, default=4)
    ap.add_argument("seeds", help="comma-separated, e.g. 300,301")
    ap.add_argument("--sim", default="lite")
    ap.add_argument("--reward-baseline", default="0.1")
    ap.add_argument("--ticks", type=int, default=1500)
    ap.add_argument(
        "--learner", default="{}", help='more learner options, JSON: {"exceptions": true}'
    )
    args = ap.parse_args(argv)
    rb = None if args.reward_baseline == "none" else float(args.reward_baseline)
    if args.mode.startswith("rest"):
        exploration.GaitVariants._players = _rest_players
    if args.mode == "clock":
        exploration.GaitVariants._players = _clock_players
    if args.mode.endswith("veto"):
        _install_veto(args.veto_min)
    best = oracle(args.sim, RobotSpec()).bl_per_s
    fractions = []
    for seed in (int(s) for s in args.seeds.split(",")):
        t0 = time.perf_counter()
        learner = {"reward_baseline": rb, **json.loads(args.learner)}
        e = KIT.replace(seed=seed, ticks=args.ticks, sim=args.sim, learner=learner)
        net = None
        if args.mode == "apart":
            env, net = build(e)
            env.close()
            net.separate(0, 0)
        net, _ = train_run(e, controller=net)
        env = env_of(e)
        try:
            speed, phases = greedy_speed(env, net)
        finally:
            env.close()
        rules = deciding_rules(net, phases)["module"]
        gait = {
            "/".join(map(str, x)): "".join(str(int(v)) for v in net.greedy_action(np.array(x)))
            for x in phases
        }
        fractions.append(speed.bl_per_s / best)
        row = {
            "seed": seed,
            "fraction": round(fractions[-1], 4),
            "module_rules_deciding": [r["rule"] for r in rules],
            "exceptions": [str(r) for r in net.rules_ if r.exception],
            "gait": gait,
            "wall_s": round(time.perf_counter() - t0, 1),
        }
        print(json.dumps(row, ensure_ascii=False), flush=True)
    q25, q75 = np.percentile(fractions, [25, 75])
    median = np.median(fractions)
    print(f"{args.mode} {args.sim} rb={rb}: median {median:.2f} [{q25:.2f}, {q75:.2f}]")


if __name__ == "__main__":
    main()
