"""Jupyter widgets (ipywidgets) to look inside the learner: rules, neurons, gaits, training.

* :class:`RuleInspector` — the rule base: filter by scope (general / type-specific /
  module-specific), sort by estimate, support or p-value, pick a rule to see its
  specialization chain (parent links up to the root ``∀i (Y(i) → r)``) and the experience
  records it covers.
* :class:`ModuleView` — for every module and phase (input combination) the output its
  neuron sends greedily and the rule that decides.
* :class:`GaitPlayer` — a slider over the ticks of a training run: the robot (lite model,
  replayed), every module's level and the rules that fired at that tick.
* :class:`TrainingDashboard` — trains a network online and redraws the greedy / walked
  speed, the rule counts and the current gait while it runs.

Every widget keeps its logic in plain methods (``rows``, ``chain``, ``covered``, ``cells``,
``show``, ``run``) that work without a browser; ``.widget`` is the ipywidgets container and
the object displays itself in a notebook. Figures are matplotlib (Agg) PNGs in
``ipywidgets.Image``, tables are HTML: everything works headless.
"""

from __future__ import annotations

import html
import io
import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import ipywidgets as W
import numpy as np

from multiped_lite.limits import check_int, check_seed, check_ticks
from multiped_lite.logic.experience import Experience
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.neuron import Decision
from multiped_lite.logic.rules import Rule, RuleSet

__all__ = ["RuleInspector", "ModuleView", "GaitPlayer", "TrainingDashboard", "SCOPES", "SORTS"]

SCOPES = ("all", "general", "specific", "type", "module")
SORTS = ("estimate", "support", "p_value", "n_records", "id")


# ---------------------------------------------------------------------------- helpers
def _table(headers: Sequence[str], rows: Sequence[Sequence[Any]], cls: str = "") -> str:
    """An HTML table (cells escaped)."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows
    )
    style = (
        "<style>.mpl-tab{border-collapse:collapse;font-size:12px}"
        ".mpl-tab td,.mpl-tab th{border:1px solid #ccc;padding:1px 6px;text-align:left;"
        "line-height:1.35}"
        ".mpl-tab th{background:#eee}</style>"
    )
    return f'{style}<table class="mpl-tab {cls}"><tr>{head}</tr>{body}</table>'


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
    """

    def __init__(self, source: LogicNetwork | RuleSet, experience: Experience | None = None):
        self.rules, self.network = _rules_of(source)
        self._own_experience = experience is None and self.network is not None
        if self._own_experience:
            experience = self.network.experience_
        if experience is not None and not isinstance(experience, Experience):
            raise TypeError(f"experience must be an Experience, got {type(experience).__name__}")
        self.experience = experience
        self.vocabulary = self.rules.vocabulary
        if self.vocabulary is None and self.network is not None:
            self.vocabulary = self.network.vocabulary_
        self._build()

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
        return [r.to_dict() for r in rules]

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
            f"{len(self.rules.roots())} roots &middot; showing {len(rows)}"
        )
        self.table.value = _table(
            ["id", "scope", "rule", "r", "support", "records", "p", "parent", "maximal"],
            [
                [
                    f"#{d['id']}",
                    d["scope"],
                    d["formula"],
                    _fmt(d["estimate"]),
                    _fmt(d["support"], ".1f"),
                    d["n_records"],
                    _fmt(d["p_value"], ".2g"),
                    "" if d["parent"] is None else f"#{d['parent']}",
                    "yes" if d["maximal"] else "",
                ]
                for d in rows
            ],
        )
        old = self.rule_w.value
        self.rule_w.options = [(f"#{d['id']} {d['formula']}", d["id"]) for d in rows]
        ids = [d["id"] for d in rows]
        self.rule_w.value = old if old in ids else (ids[0] if ids else None)
        self._update_detail()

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
            f"<li>#{c.id} [{html.escape(c.scope)}] {html.escape(str(c))}"
            + ("" if c.p_value is None else f" (p={c.p_value:.2g})")
            + "</li>"
            for c in self.chain(rid)
        )
        parts = [
            f'<div style="line-height:1.4"><p>{html.escape(r.explain())}</p>',
            f"<b>specialization chain</b> (root first)<ol>{chain}</ol>",
        ]
        if self.experience is not None and self.vocabulary is not None:
            cov = self.covered(rid, limit=6)
            mods = ", ".join(f"module {k}: {v}" for k, v in cov["by_module"].items())
            parts.append(
                f"<b>covered experience</b>: {cov['n_records']} records in {cov['n_cycles']} "
                f"cycles, mean reward {_fmt(cov['mean_reward'])} ({html.escape(mods)}); "
                "the most recent:"
            )
            parts.append(
                _table(
                    ["tick", "module", "inputs", "output", "reward"],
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
    the network's fallback decides (shown as such).
    """

    def __init__(self, network: LogicNetwork, spec=None):
        if not isinstance(network, LogicNetwork):
            raise TypeError(f"network must be a LogicNetwork, got {type(network).__name__}")
        if spec is not None and spec.pattern != network.pattern:
            raise ValueError(f"spec pattern {spec.pattern!r} != network's {network.pattern!r}")
        self.network = network
        self.spec = spec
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
        """(phase, module 1-based) -> level, symbol, rule id (None: fallback), reason."""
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
        n, pat = self.network.n_neurons, self.network.pattern
        rows = []
        for x in self.phases:
            row = [list(x)]
            for j in range(1, n + 1):
                c = cells[(x, j)]
                row.append(
                    f"{c['symbol']} " + ("(fallback)" if c["rule"] is None else f"#{c['rule']}")
                )
            rows.append(row)
        self.grid.value = "<b>greedy output (deciding rule) per phase and module</b>" + _table(
            ["inputs", *[f"{j} {pat[j - 1]}" for j in range(1, n + 1)]], rows
        )
        m = self.module_w.value
        lines = []
        for x in self.phases:
            c = cells[(x, m)]
            text = (
                str(c["decision"])
                if c["rule"] is not None
                else (
                    f"module {m}: input={list(x)} -> output(i)={c['symbol']} ({c['reason']}: "
                    "no accepted rule applies)"
                )
            )
            per_level = self.network.neurons_[m - 1].explain(x).splitlines()[1:]
            lines.append(
                f"<li>{html.escape(text)}<pre style='margin:0;font-size:11px'>"
                f"{html.escape(chr(10).join(per_level))}</pre></li>"
            )
        self.detail.value = (
            f"<b>module {m} ({pat[m - 1]})</b>: the decision in every phase, and what each "
            f"output is predicted to earn<ul>{''.join(lines)}</ul>"
        )


# ---------------------------------------------------------------------------- gait player
class GaitPlayer(_Displayable):
    """A slider over the ticks of a training run: robot, levels, the rules that fired.

    ``result``: a `train.TrainResult` (or a mapping with an ``"actions"`` array, e.g. a
    loaded ``history.npz``). A lite-model run is replayed from its seed to draw the robot
    (checked against the recorded positions). ``decisions``: per tick the neurons'
    `Decision` list (what `TrainingDashboard` records) to show the rules that fired.
    """

    def __init__(self, result, spec=None, decisions: Sequence[Sequence[Decision]] | None = None):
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
        if decisions is None:
            decisions = getattr(result, "decisions", None)
        if decisions is not None and len(decisions) != len(self.actions):
            raise ValueError(f"{len(decisions)} decision lists for {len(self.actions)} ticks")
        self.spec = spec
        self.decisions = decisions
        self.n_ticks = len(self.actions)
        self._snaps: list = []  # lite snapshots after ticks 1..k (replayed lazily)
        self._env = None
        self.replay_ok: bool | None = None if self.sim == "lite" else False
        self._build()

    def snapshot(self, tick: int):
        """The lite model's state after ``tick`` (1-based), replayed; None if not replayable."""
        if self.replay_ok is False:
            return None
        if self._env is None:
            from multiped_lite.env import make_env

            self._env = make_env("lite", spec=self.spec)
            self._env.reset(seed=self.seed)
        while len(self._snaps) < tick:
            k = len(self._snaps)
            _, _, _, _, info = self._env.step(self.actions[k])
            if self.forward_m is not None and info["forward_m"] != self.forward_m[k]:
                self.replay_ok = False  # e.g. a run with faults: the replay would be wrong
                self._snaps.clear()
                return None
            self._snaps.append(self._env.unwrapped.sim.snapshot())
        self.replay_ok = True if self.replay_ok is None else self.replay_ok
        return self._snaps[tick - 1]

    def state(self, tick: int) -> dict:
        """What the player shows at ``tick``: levels sent, position, the rules that fired."""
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
            "fired": fired,
        }

    def figure(self, tick: int):
        """Matplotlib figure: the robot (lite replay) and a bar of every module's level."""
        from multiped_lite.viz import _figure, draw_side, draw_top

        st = self.state(tick)
        snap = self.snapshot(tick)
        fig = _figure(720, 300)
        if snap is not None:
            draw_top(fig.add_axes((0.05, 0.45, 0.5, 0.45)), snap, self.spec)
            draw_side(fig.add_axes((0.05, 0.08, 0.5, 0.25)), snap, self.spec)
            ax = fig.add_axes((0.63, 0.12, 0.35, 0.75))
        else:
            ax = fig.add_axes((0.1, 0.12, 0.85, 0.75))
        from multiped_lite.viz import COLORS

        n = self.spec.n_modules
        ax.bar(
            np.arange(1, n + 1),
            np.array(st["levels"]) + 0.15,
            bottom=-0.15,
            color=[COLORS[t] for t in self.spec.pattern],
        )
        ax.set_ylim(-0.3, self.spec.n_levels - 0.5)
        ax.set_yticks(range(self.spec.n_levels))
        ax.set_xticks(range(1, n + 1))
        ax.set_xlabel("module", fontsize=7)
        ax.set_title(f"tick {tick}: level sent per module", fontsize=8)
        ax.tick_params(labelsize=6)
        return fig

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
        if self.replay_ok is False and self.sim is not None:
            text += " <i>(robot not drawn: the run cannot be replayed in the lite model)</i>"
        if st["fired"] is not None:
            text += (
                "<ul>"
                + "".join(f"<li>{html.escape(f['text'])}</li>" for f in st["fired"])
                + "</ul>"
            )
        self.info.value = text


# ---------------------------------------------------------------------------- dashboard
class TrainingDashboard(_Displayable):
    """Train a `LogicNetwork` online on ``env`` and watch it learn.

    `run` drives `train.train`'s loop (same seed, same ticks: bitwise the same run) and redraws
    every ``update_every`` ticks: greedy and walked speed, rule counts (general / specific)
    and the current greedy gait. Further calls of `run` continue the same run.
    ``target_bl_per_s``: a speed to draw as a dashed line (e.g. the oracle's).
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
    ):
        from multiped_lite.train import check_controller, check_env

        if not isinstance(network, LogicNetwork):
            raise TypeError(f"network must be a LogicNetwork, got {type(network).__name__}")
        base = check_env(env)
        if base.robot.pattern != network.pattern:
            raise ValueError(f"env pattern {base.robot.pattern!r} != network's {network.pattern!r}")
        check_controller(network, base.robot)
        eval_every = check_int(eval_every, "eval_every", 0)
        if eval_env is not None:
            check_env(eval_env, base.robot, "eval_env")
        self.env, self.network, self.eval_every = env, network, eval_every
        self.seed = check_seed(seed)
        if eval_every and eval_env is None:
            from multiped_lite.env import make_env

            eval_env = make_env(base.sim_name, spec=base.robot, **base.options)
        self.eval_env = eval_env
        self.record_decisions = record_decisions
        self.target_bl_per_s = target_bl_per_s
        self.tick = 0
        self._obs = None
        self._res = None  # the run so far (a train.TrainResult)
        self.counts: list[tuple[int, int, int]] = []  # (tick, general, specific) on change
        self.decisions: list[list[Decision]] = []
        self._build()

    def run(self, ticks: int, update_every: int = 50):
        """Train ``ticks`` more ticks, redrawing every ``update_every``; returns the
        `TrainResult` of the whole run so far."""
        from multiped_lite.train import _Loop

        n = self.env.unwrapped.robot.n_modules
        check_ticks(ticks, n)
        check_int(update_every, "update_every", 1)
        end = check_ticks(self.tick + ticks, n, f"{self.tick} ticks so far + ticks")
        env, net = self.env, self.network
        first = self._res is None
        res = self._empty(end) if first else self._res.extended(end)
        self._res = res
        loop = _Loop(env, net, res, self.eval_every, self.eval_env, None, None)
        if first:
            self._obs, _ = env.reset(seed=self.seed)
            loop.switch_faults(0)
        n_cycles = len(res.cycles)

        def on_tick(t: int) -> None:
            nonlocal n_cycles
            if self.record_decisions:
                self.decisions.append(list(net.decisions_))
            self.tick = t
            if len(res.cycles) != n_cycles:
                n_cycles = len(res.cycles)
                self._count(t)
            if t % update_every == 0 or t == end:
                self._update()

        loop.run(self._obs, self.tick + 1, False, on_tick)
        self._obs = loop.obs
        return self.result()

    def _empty(self, ticks: int):
        from multiped_lite.train import TrainResult

        base, n = self.env.unwrapped, self.network.n_neurons
        return TrainResult(
            sim=base.sim_name,
            pattern=base.robot.pattern,
            seed=self.seed,
            ticks=ticks,
            obs=np.zeros((ticks, 2), dtype=np.int64),
            actions=np.zeros((ticks, n), dtype=np.int64),
            progress_m=np.zeros(ticks),
            forward_m=np.zeros(ticks),
            tick_s=base.robot.tick_s,
            body_length_m=base.robot.body_length_m,
        )

    @property
    def greedy(self) -> list[tuple[int, float]]:
        return [] if self._res is None else self._res.greedy

    @property
    def cycles(self) -> list[dict]:
        return [] if self._res is None else self._res.cycles

    @property
    def forward_m(self) -> np.ndarray:
        return np.zeros(0) if self._res is None else self._res.forward_m[: self.tick]

    def _counts_now(self) -> tuple[int, int]:
        """(general, specific) accepted rules now; type- and module-specific are specific."""
        acc = self.network.rules_.accepted()
        n_gen = sum(r.scope == "general" for r in acc)
        return n_gen, len(acc) - n_gen

    def _count(self, tick: int) -> None:
        c = (tick, *self._counts_now())
        if not self.counts or self.counts[-1][1:] != c[1:]:
            self.counts.append(c)

    def result(self):
        """The run so far as a `train.TrainResult` (with ``decisions`` per tick)."""
        res = self._empty(0) if self._res is None else self._res.extended(self.tick)
        res.decisions = self.decisions if self.record_decisions else None
        return res

    def player(self) -> GaitPlayer:
        """A `GaitPlayer` over the run so far, with the rules that fired."""
        res = self.result()
        return GaitPlayer(res, self.env.unwrapped.robot, decisions=res.decisions)

    def current_gait(self) -> dict[tuple[int, ...], list[str]]:
        """The greedy gait now: per phase the symbol every module sends."""
        net, voc = self.network, self.network.vocabulary_
        return {
            x: [voc.symbol(i, int(lv)) for i, lv in enumerate(levels)]
            for x, levels in net.policy_table().items()
        }

    def figure(self):
        """Speed curves and rule counts so far."""
        from multiped_lite.viz import _figure

        fig = _figure(720, 280)
        ax = fig.add_axes((0.08, 0.17, 0.4, 0.7))
        spec = self.env.unwrapped.robot
        if self.greedy:
            g = np.array(self.greedy)
            ax.plot(g[:, 0], g[:, 1], "o-", ms=3, label="greedy")
        if self.target_bl_per_s is not None:
            ax.axhline(self.target_bl_per_s, color="0.4", ls="--", lw=1, label="target")
        if self.tick:
            k = max(1, min(self.eval_every or 50, self.tick))
            f = np.concatenate([[0.0], self.forward_m])
            walked = (f[k:] - f[:-k]) / spec.body_length_m / (k * spec.tick_s)
            ax.plot(np.arange(k, self.tick + 1), walked, lw=1, label=f"walked ({k} ticks)")
        ax.set_xlabel("tick", fontsize=7)
        ax.set_ylabel("BL/s", fontsize=7)
        ax.set_title("speed", fontsize=8)
        ax.tick_params(labelsize=6)
        if self.tick:
            ax.legend(fontsize=6)
        bx = fig.add_axes((0.58, 0.17, 0.4, 0.7))
        if self.tick:
            c = np.array([(0, 0, 0), *self.counts, (self.tick, *self._counts_now())])
            bx.step(c[:, 0], c[:, 1], where="post", label="general")
            bx.step(c[:, 0], c[:, 2], where="post", label="specific")
            bx.legend(fontsize=6)
        bx.set_xlabel("tick", fontsize=7)
        bx.set_title("accepted rules", fontsize=8)
        bx.tick_params(labelsize=6)
        return fig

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
        n_gen, n_spec = self._counts_now()
        self.status.value = (
            f"<b>tick {self.tick}</b> &middot; {len(self.cycles)} cycles &middot; greedy "
            f"{g} BL/s &middot; rules: {n_gen} general, {n_spec} specific"
        )
        gait = self.current_gait()
        pat = self.network.pattern
        self.gait.value = "<b>current greedy gait</b>" + _table(
            ["inputs", *[f"{j + 1} {t}" for j, t in enumerate(pat)]],
            [[list(x), *s] for x, s in gait.items()],
        )
