"""Jupyter widgets (ipywidgets) to look inside the learner: rules, neurons, gaits, training.

* :class:`RuleInspector` — the rule base: filter by scope (general / type-specific /
  module-specific), sort by estimate, support or p-value, pick a rule to see its
  specialization chain (parent links up to the root ``∀i (Y(i) → r)``) and the experience
  records it covers; on a fault run, the faults, the modules kept apart and the rules
  naming a faulty module.
* :class:`ModuleView` — for every module and phase (input combination) the output its
  neuron sends greedily and the rule that decides, each cell marked by that rule's scope
  (general, type or module rule, or the fallback) with a legend.
* :class:`GaitPlayer` — a slider over the ticks of a training run: the robot (lite model,
  replayed, with the run's faults), every module's level and the rules that fired at that
  tick; faulty modules and the faulty span marked.
* :class:`TrainingDashboard` — trains a network online (through a fault schedule, if
  given) and redraws the greedy / walked speed, the rules by scope and the current gait.

Every widget keeps its logic in plain methods (``rows``, ``chain``, ``covered``, ``cells``,
``state``, ``run``) that work without a browser; ``.widget`` is the ipywidgets container and
the object displays itself in a notebook. Figures are drawn by `multiped_lite.plots`
(matplotlib Agg PNGs in ``ipywidgets.Image``), tables are HTML: everything works headless.
Rule estimates are shown with their unit, metres per tick (`REWARD_UNIT`). Faults are given
as `train`'s fault schedule ``{tick: faults}`` (`fault_schedule`).
"""

from __future__ import annotations

import html
import io
import itertools
import re
from collections.abc import Mapping, Sequence
from typing import Any

import ipywidgets as W
import numpy as np

from multiped_lite.limits import check_int, check_seed, check_ticks
from multiped_lite.logic.experience import Experience
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.neuron import Decision
from multiped_lite.logic.rules import Rule, RuleSet

__all__ = [
    "REWARD_UNIT",
    "SCOPES",
    "SCOPE_MARKS",
    "SORTS",
    "GaitPlayer",
    "ModuleView",
    "RuleInspector",
    "TrainingDashboard",
    "fault_schedule",
    "faults_during",
    "scope_kind",
]

SCOPES = ("all", "general", "specific", "type", "module")
SORTS = ("estimate", "support", "p_value", "n_records", "id")


# ---------------------------------------------------------------------------- helpers
_TABLE_STYLE = (
    "<style>.mpl-tab{border-collapse:collapse;font-size:12px}"
    ".mpl-tab td,.mpl-tab th{border:1px solid #ccc;padding:1px 6px;text-align:left;"
    "line-height:1.35}"
    ".mpl-tab th{background:#eee}</style>"
)


def _table(headers: Sequence[str], rows: Sequence[Sequence[Any]], cls: str = "") -> str:
    """An HTML table (cells escaped)."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows
    )
    return f'{_TABLE_STYLE}<table class="mpl-tab {cls}"><tr>{head}</tr>{body}</table>'


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=2 * fig.dpi)  # shown at half size: sharp
    return buf.getvalue()


def _fmt(v: float | None, spec: str = ".4g") -> str:
    return "" if v is None or (isinstance(v, float) and np.isnan(v)) else format(v, spec)


class _Displayable:
    """Displays as its ``.widget`` in a notebook."""

    widget: W.Widget

    def _repr_mimebundle_(self, **kwargs):
        return self.widget._repr_mimebundle_(**kwargs)


def _rules_of(source) -> tuple[RuleSet, LogicNetwork | None]:
    if isinstance(source, LogicNetwork):
        return source.rules_, source
    if isinstance(source, RuleSet):
        return source, None
    raise TypeError(f"source must be a LogicNetwork or a RuleSet, got {type(source).__name__}")


REWARD_UNIT = "m/tick"
"""The unit of the robot's step-cycle reward, so of every rule estimate: metres per tick."""

SCOPE_MARKS = {
    "general": ("G", "#d7e6f7", "general rule: one rule for every module"),
    "type": ("T", "#fde1c3", "type rule: for all modules of one type, type(i)=S or L"),
    "module": ("M", "#f5c9c9", "module rule: for this module only, i=j"),
    "fallback": ("–", "#eeeeee", "fallback: no accepted rule applies"),
}
"""How `ModuleView` marks a cell by the scope of the rule that decides it: letter, colour,
meaning."""


def scope_kind(rule: Rule | None) -> str:
    """``"general"``, ``"type"`` or ``"module"``: which modules `rule` speaks of (``"fallback"``
    for no rule)."""
    if rule is None:
        return "fallback"
    if rule.module is not None:
        return "module"
    return "type" if rule.module_type is not None else "general"


def _with_unit(value: float | None, unit: str, spec: str = ".4g") -> str:
    text = _fmt(value, spec)
    return f"{text} {unit}" if text and unit else text


_ESTIMATE = re.compile(r"\br=(-?\d[\d.]*(?:e[-+]?\d+)?|nan)")  # "r=0.0079" in a rule's text


def _units(text: str, unit: str) -> str:
    """`text` (a rule, a decision, an explanation) with `unit` after every estimate r=..."""
    return _ESTIMATE.sub(rf"r=\1 {unit}", text) if unit else text


def _check_unit(unit) -> str:
    if not isinstance(unit, str):
        raise TypeError(f"unit={unit!r} must be a string such as {REWARD_UNIT!r} ('' for none)")
    return unit


def fault_schedule(faults, spec, ticks: int | None = None) -> dict[int, list[str]]:
    """A run's faults as a schedule ``{tick: [fault, ...]}`` (the form of `train`'s
    ``faults_at``: after that tick, 0 before the first). `faults`: None (no fault), such a
    schedule, or faults (``"reverse:4"``, a list) the robot has from the start."""
    from multiped_lite.faults import check_faults
    from multiped_lite.limits import max_ticks
    from multiped_lite.train import check_schedule

    if faults is None:
        return {}
    if isinstance(faults, Mapping):
        return check_schedule(dict(faults), spec, ticks or max_ticks(spec.n_modules))
    return {0: [str(f) for f in check_faults(faults, spec)]}


def faults_during(schedule: Mapping[int, Sequence[str]], tick: int) -> list[str]:
    """The faults acting during `tick` (1-based) under `schedule` (a switch after tick s acts
    from tick s + 1)."""
    past = [t for t in schedule if t < tick]
    return list(schedule[max(past)]) if past else []


def _fault_modules(schedule: Mapping[int, Sequence[str]]) -> set[int]:
    """The modules (1-based) any fault of the schedule names."""
    from multiped_lite.faults import parse_faults

    return {
        f.module for fs in schedule.values() for f in parse_faults(list(fs)) if f.module is not None
    }


def _schedule_text(schedule: Mapping[int, Sequence[str]]) -> str:
    parts = []
    for t, fs in schedule.items():
        what = ", ".join(fs) if fs else "repaired"
        parts.append(f"{what} from the start" if t == 0 else f"{what} after tick {t}")
    return "; ".join(parts)


def _spec_of(pattern: str, n_levels: int):
    from multiped_lite.robot import RobotSpec

    return RobotSpec(pattern=pattern, n_levels=n_levels)


def _accepted_text(row: dict) -> str:
    tick = row["accepted_tick"]
    if tick is None:
        return ""
    return f"{tick}" + (" (after the fault)" if row["after_fault"] else "")


def _scope_ok(rule: Rule, scope: str) -> bool:
    if scope == "all":
        return True
    if scope == "general":
        return rule.scope == "general"
    if scope == "specific":
        return rule.scope != "general"
    if scope in ("type", "module"):
        return rule.scope.startswith(scope + " ")
    return rule.scope == scope  # "module 4", "type L"


# ---------------------------------------------------------------------------- rules
class RuleInspector(_Displayable):
    """The rule base of a `LogicNetwork` (or a `RuleSet`) and the experience behind it.

    ``experience``: the records to show under a rule (default: the network's own).
    ``faults``: the faults of the run the rules were learned in (a schedule ``{tick:
    faults}`` as `train`'s ``faults_at``, e.g. ``result.faults_at``, or faults from the
    start): the rules naming a faulty module and those accepted after a fault are marked.
    ``unit``: the unit of the rewards (the robot's: metres per tick; ``""`` for plain data).
    """

    def __init__(
        self,
        source: LogicNetwork | RuleSet,
        experience: Experience | None = None,
        *,
        faults=None,
        unit: str = REWARD_UNIT,
    ):
        self.rules, self.network = _rules_of(source)
        self.unit = _check_unit(unit)
        self._own_experience = experience is None and self.network is not None
        if self._own_experience:
            experience = self.network.experience_
        if experience is not None and not isinstance(experience, Experience):
            raise TypeError(f"experience must be an Experience, got {type(experience).__name__}")
        self.experience = experience
        self.vocabulary = self.rules.vocabulary
        if self.vocabulary is None and self.network is not None:
            self.vocabulary = self.network.vocabulary_
        self.faults = self._faults(faults)
        self.fault_modules = _fault_modules(self.faults)
        self._build()

    def _faults(self, faults) -> dict[int, list[str]]:
        if faults is None:
            return {}
        voc = self.vocabulary
        if voc is None or voc.is_plain:
            raise ValueError("faults need the rules of a robot: these rules have no robot pattern")
        return fault_schedule(faults, _spec_of(voc.pattern, voc.n_levels))

    # -------------------------------------------------------------- logic
    def _rule(self, rule_id: int) -> Rule:
        if isinstance(rule_id, bool) or not isinstance(rule_id, int | np.integer):
            raise TypeError(f"rule_id must be an integer rule id, got {rule_id!r}")
        if not 0 <= rule_id < len(self.rules):
            raise ValueError(f"no rule #{rule_id}: the rule base has ids 0..{len(self.rules) - 1}")
        return self.rules[int(rule_id)]

    def rows(self, scope: str = "all", sort: str = "estimate", roots: bool = False) -> list[dict]:
        """The rules as records, filtered and sorted.

        ``scope``: ``"all"``, ``"general"``, ``"specific"`` (type or module), ``"type"``,
        ``"module"`` or an exact scope such as ``"module 4"`` / ``"type L"``. ``sort``: by
        estimate, support or n_records (highest first), p_value (lowest first, roots last)
        or id. ``roots``: include the root rules ``∀i (Y(i) → r)``.
        """
        known = {r.scope for r in self.rules}
        if (
            scope not in SCOPES
            and scope not in known
            and not (scope.startswith(("module ", "type ")) and scope.split(" ", 1)[1].strip())
        ):
            raise ValueError(f"unknown scope {scope!r}: use one of {SCOPES} or e.g. 'module 4'")
        if sort not in SORTS:
            raise ValueError(f"unknown sort {sort!r}: use one of {SORTS}")
        rules = [r for r in self.rules if (roots or not r.is_root) and _scope_ok(r, scope)]
        if sort == "p_value":
            rules.sort(key=lambda r: (r.p_value is None, r.p_value or 0.0, r.id))
        elif sort == "id":
            rules.sort(key=lambda r: r.id)
        else:
            rules.sort(key=lambda r: (-getattr(r, sort), r.id))
        return [self._row(r) for r in rules]

    def _row(self, rule: Rule) -> dict:
        """The rule's record, with the tick it was first accepted (None: unknown) and
        whether it names a faulty module or was accepted after the first fault."""
        seen = {} if self.network is None else self.network.first_seen_
        tick = seen.get(rule.formula)
        first = min((t for t, fs in self.faults.items() if fs), default=None)
        return {
            **rule.to_dict(),
            "accepted_tick": tick,
            "names_faulty_module": rule.module in self.fault_modules,
            "after_fault": first is not None and tick is not None and tick > first,
        }

    def chain(self, rule_id: int) -> list[Rule]:
        """The specialization chain from the root down to the rule (parent links)."""
        r = self._rule(rule_id)
        return [*reversed(self.rules.ancestors(r)), r]

    def covered(self, rule_id: int, limit: int = 10, rewarded_only: bool = True) -> dict:
        """The experience records where the rule's premise and conclusion hold.

        Returns ``n_records``, ``n_cycles`` (reward units), ``mean_reward``, ``by_module``
        (module number -> count), ``by_phase`` (inputs -> count) and the ``limit`` most
        recent ``records`` (tick, module, inputs, output, reward). With the experience the
        rules were fitted on, ``n_records`` and ``mean_reward`` are the rule's
        ``n_records`` and ``estimate``.
        """
        r = self._rule(rule_id)
        if self.experience is None:
            raise ValueError("no experience given: RuleInspector(rules, experience=...)")
        voc = self.vocabulary
        if voc is None:
            raise ValueError("the rule set has no vocabulary: cannot evaluate its predicates")
        exp = self.experience
        if exp.n_inputs != voc.n_inputs:
            raise ValueError(f"experience has {exp.n_inputs} inputs, the rules {voc.n_inputs}")
        cols = exp.columns(rewarded_only=rewarded_only)
        neuron, inputs, out = cols["neuron"], cols["inputs"], cols["output"]
        apart = self._apart()
        idx = np.flatnonzero(r.covers(voc, cols, apart))
        rew = cols["reward"][idx]
        ok = ~np.isnan(rew)
        by_module = {
            int(k) + 1: int(c)
            for k, c in zip(*np.unique(neuron[idx], return_counts=True), strict=True)
        }
        phases, counts = (
            np.unique(inputs[idx], axis=0, return_counts=True) if idx.size else ([], [])
        )
        records = [
            {
                "tick": int(cols["tick"][k]),
                "module": int(neuron[k]) + 1,
                "inputs": tuple(int(v) for v in inputs[k]),
                "output": voc.symbol(int(neuron[k]), int(out[k])),
                "reward": float(cols["reward"][k]),
            }
            for k in idx[::-1][: max(0, int(limit))]
        ]
        cyc = cols["cycle"][idx]
        return {
            "n_records": int(idx.size),
            "n_cycles": int(np.unique(cyc[cyc >= 0]).size),
            "mean_reward": float(rew[ok].mean()) if ok.any() else None,
            "by_module": by_module,
            "by_phase": {
                tuple(int(v) for v in p): int(c) for p, c in zip(phases, counts, strict=True)
            },
            "records": records,
        }

    def _apart(self) -> tuple[int, ...]:
        """The modules kept apart (0-based) when the rules were found: the network's
        separation for its current rules, else what the rule set records of its search."""
        if self.network is not None and self.rules is self.network.rules_:
            return self.network.separation_.apart
        meta = self.rules.meta or {}
        return tuple(meta.get("separate", meta.get("search", {}).get("separate", ())))

    def refresh(self) -> None:
        """Re-read the network's current rules and experience (after more training)."""
        if self.network is not None:
            self.rules = self.network.rules_
            self.vocabulary = self.rules.vocabulary or self.network.vocabulary_
            if self._own_experience:
                self.experience = self.network.experience_
        self._update_list()

    # -------------------------------------------------------------- widget
    def _build(self) -> None:
        self.scope_w = W.Dropdown(options=list(SCOPES), value="all", description="scope")
        self.sort_w = W.Dropdown(options=list(SORTS), value="estimate", description="sort by")
        self.roots_w = W.Checkbox(value=False, description="roots", indent=False)
        self.rule_w = W.Select(options=[], rows=12, layout=W.Layout(width="98%"))
        self.table = W.HTML()
        self.detail = W.HTML(layout=W.Layout(width="58%"))
        self.summary = W.HTML()
        for w in (self.scope_w, self.sort_w, self.roots_w):
            w.observe(lambda _c: self._update_list(), names="value")
        self.rule_w.observe(lambda _c: self._update_detail(), names="value")
        table_box = W.Box([self.table], layout=W.Layout(max_height="230px", overflow="auto"))
        picker = W.VBox([W.Label("pick a rule:"), self.rule_w], layout=W.Layout(width="42%"))
        self.widget = W.VBox(
            [
                self.summary,
                W.HBox([self.scope_w, self.sort_w, self.roots_w]),
                table_box,
                W.HBox([picker, self.detail]),
            ]
        )
        self.widget.add_class("multiped-rule-inspector")
        self._update_list()

    def _update_list(self) -> None:
        rows = self.rows(self.scope_w.value, self.sort_w.value, self.roots_w.value)
        acc = self.rules.accepted()
        n_mod = sum(r.module is not None for r in acc)
        n_type = sum(r.module is None and r.module_type is not None for r in acc)
        self.summary.value = (
            f"<b>{len(acc)} accepted rules</b>: {len(acc) - n_mod - n_type} general, "
            f"{n_type} type-specific, {n_mod} module-specific &middot; "
            f"{len(self.rules.roots())} roots &middot; showing {len(rows)}" + self._fault_summary()
        )
        unit = f" ({self.unit})" if self.unit else ""
        self.table.value = _table(
            ["id", "scope", "rule", f"r{unit}", "support", "records", "p", "parent", "maximal"]
            + ["accepted at"],
            [
                [
                    f"#{d['id']}",
                    d["scope"] + (" (faulty)" if d["names_faulty_module"] else ""),
                    d["formula"],
                    _fmt(d["estimate"]),
                    _fmt(d["support"], ".1f"),
                    d["n_records"],
                    _fmt(d["p_value"], ".2g"),
                    "" if d["parent"] is None else f"#{d['parent']}",
                    "yes" if d["maximal"] else "exception" if d.get("exception") else "",
                    _accepted_text(d),
                ]
                for d in rows
            ],
        )
        old = self.rule_w.value
        self.rule_w.options = [(f"#{d['id']} {d['formula']}", d["id"]) for d in rows]
        ids = [d["id"] for d in rows]
        self.rule_w.value = old if old in ids else (ids[0] if ids else None)
        self._update_detail()

    def _fault_summary(self) -> str:
        """The run's faults and the modules the network keeps apart, as HTML (or "")."""
        if not self.faults:
            return ""
        text = f"<br><b>the robot's faults</b>: {html.escape(_schedule_text(self.faults))}"
        if self.network is not None:
            apart = [f"module {j + 1} (from tick {t})" for j, t in self.network.separated_]
            text += " &middot; kept apart from its type: " + (", ".join(apart) or "none")
        mods = ", ".join(map(str, sorted(self.fault_modules)))
        return text + (f" &middot; rules naming module {mods} are marked (faulty)" if mods else "")

    def select(self, rule_id: int) -> None:
        """Show this rule (switching the filter to "all" if it is hidden)."""
        r = self._rule(rule_id)
        if r.id not in [v for _, v in self.rule_w.options]:
            self.roots_w.value = self.roots_w.value or r.is_root
            self.scope_w.value = "all"
        self.rule_w.value = r.id

    def _update_detail(self) -> None:
        rid = self.rule_w.value
        if rid is None:
            self.detail.value = "<i>no rule in this selection</i>"
            return
        r = self.rules[rid]
        chain = "".join(
            f"<li>#{c.id} [{html.escape(c.scope)}] {html.escape(_units(str(c), self.unit))}"
            + ("" if c.p_value is None else f" (p={c.p_value:.2g})")
            + "</li>"
            for c in self.chain(rid)
        )
        explain = _units(r.explain(), self.unit)
        parts = [
            f'<div style="line-height:1.4"><p>{html.escape(explain)}</p>',
            f"<b>specialization chain</b> (root first)<ol>{chain}</ol>",
        ]
        if self.experience is not None and self.vocabulary is not None:
            cov = self.covered(rid, limit=6)
            mods = ", ".join(f"module {k}: {v}" for k, v in cov["by_module"].items())
            parts.append(
                f"<b>covered experience</b>: {cov['n_records']} records in {cov['n_cycles']} "
                f"cycles, mean reward {_with_unit(cov['mean_reward'], self.unit)} "
                f"({html.escape(mods)}); "
                "the most recent:"
            )
            parts.append(
                _table(
                    [
                        "tick",
                        "module",
                        "inputs",
                        "output",
                        "reward" + (f" ({self.unit})" * bool(self.unit)),
                    ],
                    [
                        [d["tick"], d["module"], list(d["inputs"]), d["output"], _fmt(d["reward"])]
                        for d in cov["records"]
                    ],
                )
            )
        self.detail.value = "".join(parts) + "</div>"


# ---------------------------------------------------------------------------- modules
class ModuleView(_Displayable):
    """What every neuron sends in every phase (input combination) and which rule decides.

    The levels are exactly ``network.greedy_action(phase)``; where no accepted rule applies
    the network's fallback decides (shown as such). Every cell is marked by the scope of the
    rule that decides it (`SCOPE_MARKS`: general, type or module rule, or the fallback),
    explained in a legend under the grid. ``unit``: the unit of the predicted rewards.
    """

    def __init__(self, network: LogicNetwork, spec=None, *, unit: str = REWARD_UNIT):
        if not isinstance(network, LogicNetwork):
            raise TypeError(f"network must be a LogicNetwork, got {type(network).__name__}")
        if spec is not None and spec.pattern != network.pattern:
            raise ValueError(f"spec pattern {spec.pattern!r} != network's {network.pattern!r}")
        self.network = network
        self.spec = spec
        self.unit = _check_unit(unit)
        self._build()

    @property
    def phases(self) -> list[tuple[int, ...]]:
        """Every input combination, in order."""
        return list(itertools.product(*[range(s) for s in self.network.vocabulary_.input_sizes]))

    def decisions(self, phase: Sequence[int]) -> list[Decision]:
        """Each neuron's greedy `Decision` for these inputs (reason "no rule": fallback)."""
        x = self.network._obs(phase)
        return [n.greedy(x, -1) for n in self.network.neurons_]

    def cells(self) -> dict[tuple[tuple[int, ...], int], dict]:
        """(phase, module 1-based) -> level, symbol, rule id (None: fallback), reason, the
        rule's ``scope`` (`scope_kind`: general / type / module / fallback) and
        ``estimate`` (its predicted reward, None for the fallback)."""
        net, voc = self.network, self.network.vocabulary_
        out = {}
        for x in self.phases:
            levels = net.greedy_action(x)
            for d in self.decisions(x):
                lv = int(levels[d.neuron])
                out[(x, d.neuron + 1)] = {
                    "level": lv,
                    "symbol": voc.symbol(d.neuron, lv),
                    "rule": None if d.rule is None else d.rule.id,
                    "scope": scope_kind(d.rule),
                    "estimate": None if d.rule is None else d.rule.estimate,
                    "reason": d.reason
                    if d.reason == "rule"
                    else f"fallback ({net.config.greedy_fallback})",
                    "decision": d,
                }
        return out

    def refresh(self) -> None:
        """Redraw (after more training)."""
        self._update()

    def _build(self) -> None:
        n = self.network.n_neurons
        pat = self.network.pattern
        self.module_w = W.Dropdown(
            options=[(f"module {i + 1} ({pat[i]})", i + 1) for i in range(n)],
            value=1,
            description="module",
        )
        self.grid = W.HTML()
        self.detail = W.HTML()
        self.module_w.observe(lambda _c: self._update(), names="value")
        self.widget = W.VBox([self.grid, self.module_w, self.detail])
        self.widget.add_class("multiped-module-view")
        self._update()

    def _update(self) -> None:
        cells = self.cells()
        self.grid.value = self._grid(cells) + _scope_legend()
        self.detail.value = self._detail(cells, self.module_w.value)

    def _grid(self, cells: dict) -> str:
        """The phase x module table, each cell coloured and lettered by its rule's scope."""
        n, pat = self.network.n_neurons, self.network.pattern
        head = "".join(
            f"<th>{html.escape(h)}</th>"
            for h in ["inputs", *[f"{j} {pat[j - 1]}" for j in range(1, n + 1)]]
        )
        body = []
        for x in self.phases:
            tds = [f"<td>{html.escape(str(list(x)))}</td>"]
            for j in range(1, n + 1):
                tds.append(self._cell(cells[(x, j)]))
            body.append("<tr>" + "".join(tds) + "</tr>")
        return (
            f"{_TABLE_STYLE}<b>greedy output per phase and module, marked by the scope of "
            f"the rule that decides it</b>"
            f'<table class="mpl-tab mpl-scopes"><tr>{head}</tr>{"".join(body)}</table>'
        )

    def _cell(self, c: dict) -> str:
        letter, color, meaning = SCOPE_MARKS[c["scope"]]
        if c["rule"] is None:
            tip, rule = meaning, "fallback"
        else:
            r = self.network.rules_[c["rule"]]
            tip = f"#{r.id} [{r.scope}] {r.formula}, r={_with_unit(r.estimate, self.unit)}"
            rule = f"#{c['rule']}"
        return (
            f'<td class="scope-{c["scope"]}" style="background:{color}" '
            f'title="{html.escape(tip)}"><b class="scope-mark">{letter}</b> '
            f"{html.escape(c['symbol'])} <small>{rule}</small></td>"
        )

    def _detail(self, cells: dict, m: int) -> str:
        """Module `m`'s decision in every phase and what each output is predicted to earn."""
        pat = self.network.pattern
        lines = []
        for x in self.phases:
            c = cells[(x, m)]
            if c["rule"] is not None:
                r = self.network.rules_[c["rule"]]
                text = f"{_units(str(c['decision']), self.unit)} [{r.scope} rule]"
            else:
                text = (
                    f"module {m}: input={list(x)} -> output(i)={c['symbol']} ({c['reason']}: "
                    "no accepted rule applies)"
                )
            per_level = self.network.neurons_[m - 1].explain(x).splitlines()[1:]
            per_level = [_units(line, self.unit) for line in per_level]
            lines.append(
                f"<li>{html.escape(text)}<pre style='margin:0;font-size:11px'>"
                f"{html.escape(chr(10).join(per_level))}</pre></li>"
            )
        unit = f" (in {self.unit})" if self.unit else ""
        return (
            f"<b>module {m} ({pat[m - 1]})</b>: the decision in every phase, and what each "
            f"output is predicted to earn{unit}<ul>{''.join(lines)}</ul>"
        )


def _scope_legend() -> str:
    """The legend of the scope marks, as HTML."""
    items = " ".join(
        f'<span class="scope-legend-{kind}" style="background:{color};padding:1px 5px;'
        f'margin-right:8px"><b>{letter}</b> {html.escape(meaning)}</span>'
        for kind, (letter, color, meaning) in SCOPE_MARKS.items()
    )
    return f'<div class="mpl-scope-legend" style="font-size:12px;margin:4px 0">{items}</div>'


# ---------------------------------------------------------------------------- gait player
class GaitPlayer(_Displayable):
    """A slider over the ticks of a training run: robot, levels, the rules that fired.

    ``result``: a `train.TrainResult` (or a mapping with an ``"actions"`` array, e.g. a
    loaded ``history.npz``). A lite-model run is replayed from its seed to draw the robot
    (checked against the recorded positions). ``decisions``: per tick the neurons'
    `Decision` list (what `TrainingDashboard` records) to show the rules that fired.
    ``faults``: the run's faults, a schedule ``{tick: faults}`` as `train`'s ``faults_at``
    (switched after that tick), or faults the robot was built with (``make_env(...,
    faults=[...])``, which a result does not record); default: the result's ``faults_at``.
    The replay has them, and the faulty modules and the fault's span are marked.
    """

    def __init__(
        self,
        result,
        spec=None,
        decisions: Sequence[Sequence[Decision]] | None = None,
        *,
        faults=None,
    ):
        self._read(result, spec)
        if decisions is None:
            decisions = getattr(result, "decisions", None)
        if decisions is not None and len(decisions) != len(self.actions):
            raise ValueError(f"{len(decisions)} decision lists for {len(self.actions)} ticks")
        self.decisions = decisions
        self.n_ticks = len(self.actions)
        if faults is None:
            faults = getattr(result, "faults_at", None) or None
        self.faults = fault_schedule(faults, self.spec, self.n_ticks)
        # faults from the start (a list) are the replay robot's own: it resets with them
        self._built_with = self.faults.get(0, []) if not isinstance(faults, Mapping) else []
        self._snaps: list = []  # lite snapshots after ticks 1..k (replayed lazily)
        self._env = None
        self.replay_ok: bool | None = None if self.sim == "lite" else False
        self._build()

    def _read(self, result, spec) -> None:
        """The run's actions, positions, simulator, seed and robot, checked."""
        from multiped_lite.robot import RobotSpec

        if isinstance(result, Mapping):
            if "actions" not in result:
                raise ValueError("a history mapping needs an 'actions' array")
            self.actions = np.asarray(result["actions"], dtype=np.int64)
            self.forward_m = np.asarray(result["forward_m"]) if "forward_m" in result else None
            self.sim, self.seed, pattern = None, 0, None
        elif hasattr(result, "actions") and hasattr(result, "sim"):
            self.actions = np.asarray(result.actions, dtype=np.int64)
            self.forward_m = np.asarray(result.forward_m)
            self.sim, self.seed, pattern = result.sim, result.seed, result.pattern
        else:
            raise TypeError(f"result must be a TrainResult or a mapping, got {type(result)!r}")
        if self.actions.ndim != 2 or not len(self.actions):
            raise ValueError(
                f"actions must be a non-empty (ticks, modules) array, got {self.actions.shape}"
            )
        if spec is None:
            spec = RobotSpec(pattern=pattern) if pattern else None
        if spec is None:
            raise ValueError("a history mapping needs spec=RobotSpec(...)")
        if spec.n_modules != self.actions.shape[1]:
            raise ValueError(f"spec has {spec.n_modules} modules, the run {self.actions.shape[1]}")
        self.spec = spec

    def snapshot(self, tick: int):
        """The lite model's state after ``tick`` (1-based), replayed with the run's fault
        switches; None if the run cannot be replayed."""
        if self.replay_ok is False:
            return None
        if self._env is None:
            from multiped_lite.env import make_env

            self._env = make_env("lite", spec=self.spec, faults=self._built_with)
            self._env.reset(seed=self.seed)
            if 0 in self.faults and not self._built_with:
                self._env.unwrapped.set_faults(self.faults[0])
        while len(self._snaps) < tick:
            k = len(self._snaps)
            _, _, _, _, info = self._env.step(self.actions[k])
            if self.forward_m is not None and info["forward_m"] != self.forward_m[k]:
                self.replay_ok = False  # e.g. a fault not given: the replay would be wrong
                self._snaps.clear()
                return None
            self._snaps.append(self._env.unwrapped.sim.snapshot())
            if k + 1 in self.faults:
                self._env.unwrapped.set_faults(self.faults[k + 1])
        self.replay_ok = True if self.replay_ok is None else self.replay_ok
        return self._snaps[tick - 1]

    def state(self, tick: int) -> dict:
        """What the player shows at ``tick``: levels sent, position, the faults acting, the
        rules that fired."""
        if isinstance(tick, bool) or not isinstance(tick, int | np.integer):
            raise TypeError(f"tick must be an integer, got {tick!r}")
        if not 1 <= tick <= self.n_ticks:
            raise ValueError(f"tick {tick} outside 1..{self.n_ticks}")
        fired = None
        if self.decisions is not None:
            fired = [
                {
                    "module": d.neuron + 1,
                    "symbol": d.symbol,
                    "reason": d.reason,
                    "rule": None if d.rule is None else d.rule.id,
                    "text": str(d),
                }
                for d in self.decisions[tick - 1]
            ]
        return {
            "tick": int(tick),
            "levels": [int(v) for v in self.actions[tick - 1]],
            "forward_m": None if self.forward_m is None else float(self.forward_m[tick - 1]),
            "faults": faults_during(self.faults, tick),
            "fired": fired,
        }

    def figure(self, tick: int):
        """Matplotlib figure (`plots.gait_frame`): the robot (lite replay), every module's
        level, the faulty modules and the fault's span."""
        from multiped_lite.plots import gait_frame

        st = self.state(tick)
        return gait_frame(
            self.spec,
            st["levels"],
            tick,
            snap=self.snapshot(tick),
            faults=st["faults"],
            switches=list(self.faults.items()),
            n_ticks=self.n_ticks,
        )

    def show(self, tick: int) -> None:
        """Move the slider to ``tick`` (and redraw)."""
        self.state(tick)  # validates
        if self.slider.value == tick:
            self._update()
        else:
            self.slider.value = int(tick)

    def _build(self) -> None:
        self.slider = W.IntSlider(
            value=1, min=1, max=self.n_ticks, description="tick", continuous_update=False
        )
        self.play = W.Play(value=1, min=1, max=self.n_ticks, interval=250)
        W.jslink((self.play, "value"), (self.slider, "value"))
        self.image = W.Image(format="png", layout=W.Layout(width="720px"))
        self.info = W.HTML()
        self.slider.observe(lambda _c: self._update(), names="value")
        self.widget = W.VBox([W.HBox([self.play, self.slider]), self.image, self.info])
        self.widget.add_class("multiped-gait-player")
        self._update()

    def _update(self) -> None:
        t = self.slider.value
        st = self.state(t)
        self.image.value = _png(self.figure(t))
        pos = "" if st["forward_m"] is None else f", x = {st['forward_m']:+.3f} m"
        text = f"<b>tick {t}</b>: levels {st['levels']}{pos}"
        if self.faults:
            now = ", ".join(st["faults"]) or "none"
            text += (
                f' &middot; <span class="multiped-fault" style="color:#d62728">faults now: '
                f"{html.escape(now)}</span> (run: {html.escape(_schedule_text(self.faults))})"
            )
        if self.replay_ok is False and self.sim is not None:
            why = (
                f"only lite runs are replayed, this one is {self.sim}"
                if self.sim != "lite"
                else "the replay does not reproduce it; a faulty robot needs faults=..."
            )
            text += f" <i>(robot not drawn: {html.escape(why)})</i>"
        if st["fired"] is not None:
            text += (
                "<ul>"
                + "".join(
                    f"<li>{html.escape(_units(f['text'], REWARD_UNIT))}</li>" for f in st["fired"]
                )
                + "</ul>"
            )
        self.info.value = text


# ---------------------------------------------------------------------------- dashboard
class TrainingDashboard(_Displayable):
    """Train a `LogicNetwork` online on ``env`` and watch it learn.

    `run` steps `train.Trainer` (same seed, same ticks, same ``faults_at``: bitwise the
    run of `train.train`) and redraws every ``update_every`` ticks: greedy and walked
    speed, the accepted rules counted by scope (general, type, module) and the current
    greedy gait. Further calls of `run` continue the same run.
    ``faults_at``: a fault schedule ``{tick: faults}`` as `train`'s (switches after ticks
    not reached yet wait for a later `run`). ``target_bl_per_s``: a speed to draw as a
    dashed line (e.g. the oracle's).
    """

    def __init__(
        self,
        env,
        network: LogicNetwork,
        *,
        seed: int = 0,
        eval_every: int = 50,
        eval_env=None,
        record_decisions: bool = True,
        target_bl_per_s: float | None = None,
        faults_at: dict | None = None,
    ):
        from multiped_lite.train import check_controller, check_env

        if not isinstance(network, LogicNetwork):
            raise TypeError(f"network must be a LogicNetwork, got {type(network).__name__}")
        base = check_env(env)
        if base.robot.pattern != network.pattern:
            raise ValueError(f"env pattern {base.robot.pattern!r} != network's {network.pattern!r}")
        check_controller(network, base.robot)
        self.eval_every = check_int(eval_every, "eval_every", 0)
        if eval_env is not None:
            check_env(eval_env, base.robot, "eval_env")
        self.env, self.network, self.eval_env = env, network, eval_env
        self.seed = check_seed(seed)
        if faults_at is not None and not isinstance(faults_at, Mapping):
            raise ValueError(f"faults_at must be a dict {{tick: faults}}, got {faults_at!r}")
        self.faults = fault_schedule(faults_at, base.robot)
        self.record_decisions = record_decisions
        self.target_bl_per_s = target_bl_per_s
        self._trainer = None  # the run (a train.Trainer), from the first `run`
        self.counts: list[tuple[int, int, int, int]] = []  # (tick, general, type, module)
        self.decisions: list[list[Decision]] = []
        self._build()

    @property
    def tick(self) -> int:
        """The ticks trained so far."""
        return 0 if self._trainer is None else self._trainer.tick

    def run(self, ticks: int, update_every: int = 50):
        """Train ``ticks`` more ticks, redrawing every ``update_every``; returns the
        `TrainResult` of the whole run so far."""
        from multiped_lite.train import Trainer

        n = self.env.unwrapped.robot.n_modules
        check_ticks(ticks, n)
        check_int(update_every, "update_every", 1)
        start = self.tick
        end = check_ticks(start + ticks, n, f"{start} ticks so far + ticks")
        due = {t: f for t, f in self.faults.items() if start <= t < end}
        if self._trainer is None:
            self._trainer = Trainer(
                self.env,
                self.network,
                end,
                seed=self.seed,
                eval_every=self.eval_every,
                eval_env=self.eval_env,
                faults_at=due,
            )
        else:
            self._trainer.extend(end, faults_at=due)
        n_cycles = len(self.cycles)
        for t in self._trainer.steps():
            if self.record_decisions:
                self.decisions.append(list(self.network.decisions_))
            if len(self.cycles) != n_cycles:
                n_cycles = len(self.cycles)
                self._count(t)
            if t % update_every == 0 or t == end:
                self._update()
        return self.result()

    @property
    def _res(self):
        return None if self._trainer is None else self._trainer.result

    @property
    def greedy(self) -> list[tuple[int, float]]:
        return [] if self._res is None else self._res.greedy

    @property
    def cycles(self) -> list[dict]:
        return [] if self._res is None else self._res.cycles

    @property
    def forward_m(self) -> np.ndarray:
        return np.zeros(0) if self._res is None else self._res.forward_m[: self.tick]

    def faults_now(self) -> list[str]:
        """The faults the robot has for the next tick."""
        return faults_during(self.faults, self.tick + 1)

    def _counts_now(self) -> tuple[int, int, int]:
        """(general, type, module): the accepted rules now, by scope (`scope_kind`)."""
        kinds = [scope_kind(r) for r in self.network.rules_.accepted()]
        return tuple(kinds.count(k) for k in ("general", "type", "module"))

    def _count(self, tick: int) -> None:
        c = (tick, *self._counts_now())
        if not self.counts or self.counts[-1][1:] != c[1:]:
            self.counts.append(c)

    def result(self):
        """The run so far as a `train.TrainResult` (with ``decisions`` per tick)."""
        if self._trainer is None:
            from multiped_lite.train import empty_result

            res = empty_result(self.env.unwrapped, self.seed, 0)
        else:
            res = self._trainer.so_far()
        res.decisions = self.decisions if self.record_decisions else None
        return res

    def player(self) -> GaitPlayer:
        """A `GaitPlayer` over the run so far, with the rules that fired (and its faults)."""
        res = self.result()
        return GaitPlayer(res, self.env.unwrapped.robot, decisions=res.decisions)

    def inspector(self) -> RuleInspector:
        """A `RuleInspector` on the network now, with the run's faults so far."""
        return RuleInspector(self.network, faults=self.result().faults_at or None)

    def current_gait(self) -> dict[tuple[int, ...], list[str]]:
        """The greedy gait now: per phase the symbol every module sends."""
        net, voc = self.network, self.network.vocabulary_
        return {
            x: [voc.symbol(i, int(lv)) for i, lv in enumerate(levels)]
            for x, levels in net.policy_table().items()
        }

    def figure(self):
        """Speed curves and rule counts so far, fault switches marked
        (`plots.training_progress`)."""
        from multiped_lite.plots import training_progress

        counts = [*self.counts, (self.tick, *self._counts_now())] if self.tick else []
        return training_progress(
            self.env.unwrapped.robot,
            greedy=self.greedy,
            forward_m=self.forward_m,
            counts=counts,
            window=self.eval_every or 50,
            target=self.target_bl_per_s,
            switches=list(self.faults.items()),
        )

    def _build(self) -> None:
        self.image = W.Image(format="png", layout=W.Layout(width="720px"))
        self.status = W.HTML()
        self.gait = W.HTML()
        self.widget = W.VBox([self.status, self.image, self.gait])
        self.widget.add_class("multiped-training-dashboard")
        self._update()

    def _update(self) -> None:
        self.image.value = _png(self.figure())
        g = _fmt(self.greedy[-1][1], ".3f") if self.greedy else "–"
        n_gen, n_type, n_mod = self._counts_now()
        fault = ""
        if self.faults:
            now = ", ".join(self.faults_now()) or "none"
            fault = (
                f' &middot; <span class="multiped-fault" style="color:#d62728">faults: '
                f"{html.escape(now)}</span> (schedule: {html.escape(_schedule_text(self.faults))})"
            )
        self.status.value = (
            f"<b>tick {self.tick}</b> &middot; {len(self.cycles)} cycles &middot; greedy "
            f"{g} BL/s &middot; rules: {n_gen} general, {n_type} type, {n_mod} module{fault}"
        )
        gait = self.current_gait()
        pat = self.network.pattern
        self.gait.value = "<b>current greedy gait</b>" + _table(
            ["inputs", *[f"{j + 1} {t}" for j, t in enumerate(pat)]],
            [[list(x), *s] for x, s in gait.items()],
        )
