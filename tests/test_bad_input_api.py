"""Bad input to the API (issue 13): every case raises one clear error naming the value.

Each row of a table is a bad call; the test asserts the exception type, that the message
names the offending value, and, for writers, that no file was left changed and no
temporary left behind. The environment's cases run on both simulators. A few valid calls
at the end make sure the checks do not refuse good input.
"""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from multiped_lite import plots
from multiped_lite.animation import save_gif
from multiped_lite.baselines.evolution import evolve
from multiped_lite.baselines.hillclimb import HillClimb
from multiped_lite.baselines.qlearning import QLearning
from multiped_lite.baselines.simple import RandomPolicy, hand_policy
from multiped_lite.config import KIT, preset
from multiped_lite.env import make_env
from multiped_lite.experiments import (
    BenchmarkPlan,
    adapt,
    build,
    reproduce,
    run_benchmark,
    run_method,
)
from multiped_lite.experiments.adaptation import DEFAULT
from multiped_lite.experiments.benchmark import experiment_for, previous_result
from multiped_lite.files import write_text
from multiped_lite.gaits import play
from multiped_lite.policy import TablePolicy, evaluate, rollout
from multiped_lite.robot import RobotSpec
from multiped_lite.train import train
from multiped_lite.widgets import TrainingDashboard

SIMS = ("lite", "bullet")
SPEC = RobotSpec()
ZEROS = np.zeros(SPEC.n_modules, dtype=np.int64)


def _case(id_, call, exc, words):
    return pytest.param(call, exc, words, id=id_)


def _temporaries(folder: Path) -> list[Path]:
    return sorted(folder.rglob(".*.tmp"))


def _snapshot(folder: Path) -> dict:
    """Every file under `folder` with its bytes (to see that nothing changed)."""
    return {p: p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# --- the environment, on both simulators -----------------------------------------------
ENV_CONSTRUCTION = [
    _case("max_ticks-float", dict(max_ticks=2.5), TypeError, "max_ticks=2.5"),
    _case("max_ticks-str", dict(max_ticks="3"), TypeError, "max_ticks='3'"),
    _case("max_ticks-bool", dict(max_ticks=True), TypeError, "max_ticks=True"),
    _case("max_ticks-zero", dict(max_ticks=0), ValueError, "max_ticks=0"),
    _case("render_size-zero", dict(render_size=(0, 0)), ValueError, r"render_size=\(0, 0\)"),
    _case("render_size-negative", dict(render_size=(-5, 10)), ValueError, "width=-5"),
    _case("render_size-huge", dict(render_size=(320, 10**6)), ValueError, "height=1000000"),
    _case("render_size-float", dict(render_size=(2.5, 10)), TypeError, "width=2.5"),
    _case("render_size-length", dict(render_size=(10,)), ValueError, r"render_size=\(10,\)"),
    _case("render_size-str", dict(render_size="big"), ValueError, "render_size='big'"),
    _case("max_cycle_ticks-1", dict(max_cycle_ticks=1), ValueError, "max_cycle_ticks=1"),
    _case("max_cycle_ticks-float", dict(max_cycle_ticks=2.5), TypeError, "max_cycle_ticks=2.5"),
    _case("cycle_rule", dict(cycle_rule="often"), ValueError, "cycle_rule.*'often'"),
    _case("reward_divisor", dict(reward_divisor="x"), ValueError, "divisor.*'x'.*reward_divisor"),
    _case("capped_reward", dict(capped_reward=0), ValueError, "capped_reward.*0"),
    _case("render_mode", dict(render_mode="human"), ValueError, "render_mode='human'"),
    _case("faults", dict(faults="reverse:9"), ValueError, "module 9"),
    _case("faults-trailing-comma", dict(faults="reverse:4,"), ValueError, "'reverse:4,'.*empty"),
    _case("faults-friction-huge", dict(faults="friction:1e308"), ValueError, r"1e\+308.*100"),
    _case("gui-str", dict(gui="yes"), TypeError, "gui='yes' must be True or False"),
    _case("gui-int", dict(gui=1), TypeError, "gui=1"),
]


@pytest.mark.parametrize("sim", SIMS)
@pytest.mark.parametrize("options, exc, words", ENV_CONSTRUCTION)
def test_bad_env_options_are_refused_at_construction(sim, options, exc, words):
    with pytest.raises(exc, match=words):
        make_env(sim, **{"render_mode": "rgb_array", **options})


@pytest.fixture(scope="module", params=SIMS)
def env(request):
    e = make_env(request.param)
    yield e
    e.close()


@pytest.mark.parametrize(
    "seed, exc",
    [
        pytest.param(True, TypeError, id="bool"),
        pytest.param(-1, ValueError, id="negative"),
        pytest.param(2.5, TypeError, id="float"),
        pytest.param("0", TypeError, id="str"),
        pytest.param(2**32, ValueError, id="too-large"),
    ],
)
def test_bad_reset_seed_is_named(env, seed, exc):
    with pytest.raises(exc, match=f"seed={seed!r}"):
        env.reset(seed=seed)


@pytest.mark.parametrize(
    "action, words",
    [
        pytest.param([0, 1, math.nan, 0, 1, 2], "nan", id="nan"),
        pytest.param([0, 1, math.inf, 0, 1, 2], "inf", id="inf"),
        pytest.param([0, 1, 2, 0, 1, 3], r"\[0, 1, 2, 0, 1, 3\]", id="level-3"),
        pytest.param([0, 1], r"\(2,\)", id="short"),
    ],
)
def test_bad_action_is_named(env, action, words):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=words):
        env.step(action)


@pytest.mark.parametrize("sim", SIMS)
@pytest.mark.parametrize(
    "call",
    [
        pytest.param(lambda e: e.reset(seed=0), id="reset"),
        pytest.param(lambda e: e.step(ZEROS), id="step"),
        pytest.param(lambda e: e.render(), id="render"),
        pytest.param(lambda e: e.set_faults(["reverse:2"]), id="set_faults"),
    ],
)
def test_a_closed_env_raises_one_clear_error(sim, call):
    e = make_env(sim, render_mode="rgb_array", render_size=(16, 12))
    e.reset(seed=0)
    e.close()
    e.close()  # twice is fine
    with pytest.raises(RuntimeError, match=f"the {sim} model is closed"):
        call(e)


# --- runners, widgets, learners ----------------------------------------------------------
def _net():
    return build(KIT)[1]


def _dash(**kw):
    kw.setdefault("eval_every", 0)
    return TrainingDashboard(make_env("lite"), _net(), **kw)


def _lite():
    return make_env("lite")


RUNNER_CASES = [
    _case("train-ticks-huge", lambda p: train(_lite(), _net(), 10**12), ValueError, "ticks="),
    _case("train-ticks-float", lambda p: train(_lite(), _net(), 2.5), TypeError, "ticks=2.5"),
    _case("train-seed", lambda p: train(_lite(), _net(), 5, seed=-1), ValueError, "seed=-1"),
    _case("train-seed-bool", lambda p: train(_lite(), _net(), 5, seed=True), TypeError, "seed"),
    _case(
        "train-eval_every",
        lambda p: train(_lite(), _net(), 5, eval_every=-1),
        ValueError,
        "eval_every=-1",
    ),
    _case(
        "train-checkpoint_every",
        lambda p: train(_lite(), _net(), 5, checkpoint_path=p / "c", checkpoint_every=0),
        ValueError,
        "checkpoint_every=0",
    ),
    _case(
        "train-checkpoint_every-without-path",
        lambda p: train(_lite(), _net(), 5, checkpoint_every=2),
        ValueError,
        "checkpoint_every=2",
    ),
    _case("train-env", lambda p: train("lite", _net(), 5), TypeError, "'lite'"),
    _case(
        "train-controller-robot",
        lambda p: train(make_env("lite", spec=RobotSpec(pattern="SLSL")), _net(), 5),
        ValueError,
        "'SLSLSL'",
    ),
    _case("train-controller", lambda p: train(_lite(), object(), 5), TypeError, "act"),
    _case(
        "reproduce-seed",
        lambda p: reproduce(KIT.replace(seed=-1), out=p / "o"),
        ValueError,
        "seed=-1",
    ),
    _case(
        "reproduce-ticks",
        lambda p: reproduce(KIT.replace(ticks=99999999999999), out=p / "o"),
        ValueError,
        "ticks=99999999999999",
    ),
    _case(
        "reproduce-sim",
        lambda p: reproduce(KIT.replace(sim="mujoco"), out=p / "o"),
        ValueError,
        "'mujoco'",
    ),
    _case(
        "reproduce-variant", lambda p: reproduce(preset("fast"), out=p / "o"), ValueError, "'fast'"
    ),
    _case(
        "reproduce-eval_every",
        lambda p: reproduce(KIT.replace(eval_every=2.5), out=p / "o"),
        TypeError,
        "eval_every=2.5",
    ),
    _case(
        "adapt-seed", lambda p: adapt(DEFAULT.replace(seed=-1), out=p / "o"), ValueError, "seed=-1"
    ),
    _case(
        "adapt-at",
        lambda p: adapt(KIT.replace(ticks=5, faults={5: ["reverse:4"]}), out=p / "o"),
        ValueError,
        "tick=5",
    ),
    _case(
        "adapt-ticks",
        lambda p: adapt(DEFAULT.replace(ticks=10**12), out=p / "o"),
        ValueError,
        "ticks=",
    ),
    _case(
        "adapt-fault",
        lambda p: adapt(KIT.replace(faults={5: ["melt:4"]}), out=p / "o"),
        ValueError,
        "'melt:4'",
    ),
    _case(
        "adapt-eval_every",
        lambda p: adapt(DEFAULT.replace(eval_every=0), out=p / "o"),
        ValueError,
        "eval_every=0",
    ),
    _case(
        "adapt-oracle-nan",
        lambda p: adapt(healthy_bl_per_s=math.nan, out=p / "o"),
        ValueError,
        "healthy_bl_per_s=nan",
    ),
    _case(
        "run_method-method",
        lambda p: run_method("magic", experiment_for("spi", ticks=10, faults={5: "reverse:4"})),
        ValueError,
        "'magic'",
    ),
    _case(
        "run_method-no-fault",
        lambda p: run_method("spi", experiment_for("spi", ticks=10)),
        ValueError,
        "one fault entry",
    ),
    _case(
        "reproduce-config-and-variant",
        lambda p: reproduce(KIT, variant="paper", out=p / "o"),
        TypeError,
        "variant",
    ),
    _case("reproduce-config-type", lambda p: reproduce(config={}, out=p / "o"), TypeError, "{}"),
    _case(
        "adapt-config-without-fault",
        lambda p: adapt(config=KIT.replace(faults={5: []}), out=p / "o"),
        ValueError,
        "one fault entry",
    ),
    _case(
        "bench-methods-empty",
        lambda p: run_benchmark(BenchmarkPlan(methods=())),
        ValueError,
        "methods=()",
    ),
    _case(
        "bench-methods-twice",
        lambda p: run_benchmark(BenchmarkPlan(methods=("walk", "walk"))),
        ValueError,
        "walk more than once",
    ),
    _case(
        "bench-sims-twice",
        lambda p: run_benchmark(BenchmarkPlan(sims=("lite", "lite"), methods=("walk",))),
        ValueError,
        "lite more than once",
    ),
    _case(
        "bench-patterns-twice",
        lambda p: run_benchmark(BenchmarkPlan(methods=("walk",), patterns=("SL", "SL"))),
        ValueError,
        "SL more than once",
    ),
    _case(
        "bench-sims-empty",
        lambda p: run_benchmark(BenchmarkPlan(sims=[])),
        ValueError,
        r"sims=\[\]",
    ),
    _case(
        "bench-patterns-str",
        lambda p: run_benchmark(BenchmarkPlan(patterns="SL")),
        TypeError,
        "'SL'",
    ),
    _case(
        "bench-method",
        lambda p: run_benchmark(BenchmarkPlan(methods=("fly",))),
        ValueError,
        "'fly'",
    ),
    _case(
        "bench-sim",
        lambda p: run_benchmark(BenchmarkPlan(sims=("mujoco",))),
        ValueError,
        "'mujoco'",
    ),
    _case("bench-seeds", lambda p: run_benchmark(BenchmarkPlan(seeds=0)), ValueError, "seeds=0"),
    _case(
        "bench-eval_every",
        lambda p: run_benchmark(BenchmarkPlan(eval_every=0)),
        ValueError,
        "eval_every=0",
    ),
    _case("bench-workers", lambda p: run_benchmark(workers=0), ValueError, "workers=0"),
    _case(
        "bench-budget",
        lambda p: run_benchmark(BenchmarkPlan(methods=("walk",), ticks=10**6, baseline_factor=100)),
        ValueError,
        "baseline_factor",
    ),
    _case(
        "bench-nothing-to-run",
        lambda p: run_benchmark(BenchmarkPlan(methods=("q-joint",), patterns=("SLSLSLSLS",))),
        ValueError,
        "nothing to run",
    ),
    _case("widget-seed", lambda p: _dash(seed=-1), ValueError, "seed=-1"),
    _case("widget-eval_every", lambda p: _dash(eval_every="5"), TypeError, "eval_every='5'"),
    _case("widget-ticks", lambda p: _dash().run(10**12), ValueError, "ticks="),
    _case("widget-update_every", lambda p: _dash().run(5, 0), ValueError, "update_every=0"),
    _case("play-cycles", lambda p: play(_lite(), "walk", 10**12), ValueError, "cycles="),
    _case(
        "play-record",
        lambda p: play(_lite(), "walk", 1, record=True),
        ValueError,
        "render_mode='rgb_array'",
    ),
    _case("play-seed", lambda p: play(_lite(), "walk", 1, seed=-1), ValueError, "seed=-1"),
    _case(
        "evaluate-warmup",
        lambda p: evaluate(_lite(), hand_policy("walk", SPEC), warmup=-1),
        ValueError,
        "warmup=-1",
    ),
    _case(
        "rollout-ticks",
        lambda p: rollout(_lite(), hand_policy("walk", SPEC), 10**12),
        ValueError,
        "ticks=",
    ),
    _case(
        "from_gait-floats",
        lambda p: TablePolicy.from_gait(np.array([[0.5, 1.0]]), 3),
        ValueError,
        "float64",
    ),
    _case(
        "policy-empty", lambda p: TablePolicy(np.zeros((0, 0, 6), int)), ValueError, r"\(0, 0, 6\)"
    ),
    _case("q-alpha", lambda p: QLearning(alpha=math.nan), ValueError, "alpha=nan"),
    _case("q-seed", lambda p: QLearning(random_state=-1), ValueError, "random_state=-1"),
    _case("hill-seed", lambda p: HillClimb(random_state=2.5), TypeError, "random_state=2.5"),
    _case("hill-measure", lambda p: HillClimb(measure=1.5), TypeError, "measure=1.5"),
    _case("random-pattern", lambda p: RandomPolicy("SX"), ValueError, "'SX'"),
    _case("evolve-budget", lambda p: evolve(_lite(), 0), ValueError, "budget_ticks=0"),
    _case("evolve-lam", lambda p: evolve(_lite(), 10, mu=4, lam=2), ValueError, "lam=2"),
    _case("spec-levels", lambda p: RobotSpec(n_levels=10**9), ValueError, "n_levels=1000000000"),
    _case(
        "train-checkpoint-missing-folder",
        lambda p: train(
            _lite(), _net(), 30, checkpoint_path=p / "no" / "c.npz", checkpoint_every=10
        ),
        ValueError,
        "checkpoint_path='.*/no/c.npz': folder '.*/no' does not exist",
    ),
    _case(
        "train-checkpoint-a-folder",
        lambda p: train(_lite(), _net(), 30, checkpoint_path=p, checkpoint_every=10),
        ValueError,
        "checkpoint_path='.*' is a folder",
    ),
    _case(
        "train-checkpoint-not-a-path",
        lambda p: train(_lite(), _net(), 30, checkpoint_path=3, checkpoint_every=10),
        TypeError,
        "checkpoint_path=3 must be a path",
    ),
]


@pytest.mark.parametrize("call, exc, words", RUNNER_CASES)
def test_bad_runner_input_is_refused_up_front(tmp_path, call, exc, words):
    with pytest.raises(exc, match=words):
        call(tmp_path)
    assert list(tmp_path.iterdir()) == [], "nothing written before the error"


# --- output folders: refused before any run, nothing changed -----------------------------
def _file(p: Path) -> Path:
    f = p / "afile"
    f.write_text("keep me\n")
    return f


def _non_gif(p: Path) -> Path:
    (p / "walk.gif").write_text("keep me\n")
    return p


def _under_file(p: Path) -> Path:
    return _file(p) / "sub"


def _artefact_folder(p: Path) -> Path:
    out = p / "out"
    (out / "summary.json").mkdir(parents=True)
    return out


def _benchmark_folder(p: Path) -> Path:
    out = p / "out"
    (out / "benchmark.png").mkdir(parents=True)
    return out


def _read_only(p: Path) -> Path:
    out = p / "ro"
    out.mkdir()
    out.chmod(0o500)
    return out


def _dangling(p: Path, name: str = "out", target: str = "nowhere") -> Path:
    """A symbolic link `name` in `p` to `target` (in `p`, missing)."""
    link = p / name
    link.symlink_to(p / target)
    return link


OUT_CASES = [
    _case(
        "reproduce-out-dangling-link",
        lambda p: reproduce(out=_dangling(p)),
        ValueError,
        "out'? is a symbolic link to a missing folder .'.*/nowhere'",
    ),
    _case("reproduce-out-file", lambda p: reproduce(out=_file(p)), ValueError, "afile"),
    _case("reproduce-out-under-file", lambda p: reproduce(out=_under_file(p)), ValueError, "sub"),
    _case(
        "reproduce-artefact-folder",
        lambda p: reproduce(out=_artefact_folder(p)),
        ValueError,
        "summary.json is a folder",
    ),
    _case(
        "reproduce-gif-not-a-gif",
        lambda p: reproduce(out=_non_gif(p)),
        ValueError,
        "walk.gif.*not a GIF",
    ),
    _case("adapt-out-file", lambda p: adapt(out=_file(p)), ValueError, "afile"),
    _case(
        "adapt-checkpoint-missing-folder",
        lambda p: adapt(out=p / "a", checkpoint_path=p / "no" / "c.npz", checkpoint_every=10),
        ValueError,
        "checkpoint_path='.*/no/c.npz': folder '.*/no' does not exist",
    ),
    _case(
        "adapt-artefact-folder",
        lambda p: adapt(out=_artefact_folder(p)),
        ValueError,
        "summary.json is a folder",
    ),
    _case("bench-out-file", lambda p: run_benchmark(out=_file(p)), ValueError, "afile"),
    _case(
        "bench-artefact-folder",
        lambda p: run_benchmark(BenchmarkPlan(methods=("walk",)), out=_benchmark_folder(p)),
        ValueError,
        "benchmark.png is a folder",
    ),
]


@pytest.mark.parametrize("call, exc, words", OUT_CASES)
def test_bad_output_folder_is_refused_before_the_runs(tmp_path, monkeypatch, call, exc, words):
    import multiped_lite.baselines.oracle as oracle_module
    import multiped_lite.train as train_module

    def no_work(*a, **k):
        raise AssertionError("the run started before the output folder was checked")

    monkeypatch.setattr(oracle_module, "oracle", no_work)
    monkeypatch.setattr(train_module, "train", no_work)
    with pytest.raises(exc, match=words):
        call(tmp_path)
    before = _snapshot(tmp_path)
    assert all(b == b"keep me\n" for b in before.values()), "no file changed"
    assert _temporaries(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_output_folder_is_refused(tmp_path):
    out = _read_only(tmp_path)
    try:
        with pytest.raises(ValueError, match="not writable"):
            reproduce(out=out)
    finally:
        out.chmod(0o700)


# --- writers: atomic, the old file whole after a failed write -----------------------------
def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1, 1))
    ax.plot([0, 1], [0, 1])
    return fig


def _frames(k=3, shape=(12, 16, 3)):
    return [np.full(shape, 40 * j, dtype=np.uint8) for j in range(k)]


def _failing_savefig(fig):
    def savefig(f, **kw):
        f.write(b"half a png")
        raise OSError("disk full")

    fig.savefig = savefig
    return fig


def _failing_pil(monkeypatch):
    from PIL import Image

    def save(self, f, **kw):
        f.write(b"GIF89a half")
        raise OSError("disk full")

    monkeypatch.setattr(Image.Image, "save", save)


WRITER_CASES = [
    _case(
        "plot-suffix",
        lambda p, m: plots.save(_figure(), p / "old.txt"),
        ValueError,
        "old.txt",
    ),
    _case(
        "plot-failing-write",
        lambda p, m: plots.save(_failing_savefig(_figure()), p / "old.png"),
        OSError,
        "disk full",
    ),
    _case("gif-folder", lambda p, m: save_gif(_frames(), p), ValueError, "is a folder"),
    _case(
        "gif-missing-folder",
        lambda p, m: save_gif(_frames(), p / "no" / "a.gif"),
        ValueError,
        "is missing",
    ),
    _case(
        "gif-onto-non-gif",
        lambda p, m: save_gif(_frames(), p / "old.txt"),
        ValueError,
        "not a GIF",
    ),
    _case("gif-fps-zero", lambda p, m: save_gif(_frames(), p / "old.gif", 0), ValueError, "fps=0"),
    _case(
        "gif-fps-nan",
        lambda p, m: save_gif(_frames(), p / "old.gif", math.nan),
        ValueError,
        "fps=nan",
    ),
    _case(
        "gif-mixed-shapes",
        lambda p, m: save_gif(_frames() + _frames(1, (8, 8, 3)), p / "old.gif"),
        ValueError,
        "frame 3",
    ),
    _case("gif-no-frames", lambda p, m: save_gif([], p / "old.gif"), ValueError, "no frames"),
    _case(
        "gif-failing-write",
        lambda p, m: (_failing_pil(m), save_gif(_frames(), p / "old.gif")),
        OSError,
        "disk full",
    ),
    _case(
        "text-missing-folder",
        lambda p, m: write_text(p / "no" / "a.txt", "x"),
        FileNotFoundError,
        r"/no/a\.txt'$",
    ),
    _case(
        "gif-link-to-missing-folder",
        lambda p, m: save_gif(_frames(), _dangling(p, "w.gif", "nowhere/w.gif")),
        ValueError,
        "symbolic link to a missing folder",
    ),
    _case(
        "text-failing-write",
        lambda p, m: write_text(p / "old.txt", "a long text " * 1000 + "\udcff"),
        UnicodeEncodeError,
        "surrogates",
    ),
]


@pytest.mark.parametrize("call, exc, words", WRITER_CASES)
def test_a_failed_write_leaves_the_old_file_whole(tmp_path, monkeypatch, call, exc, words):
    for name, data in (("old.png", b"\x89PNG old"), ("old.gif", b"GIF89a old"), ("old.txt", b"x")):
        (tmp_path / name).write_bytes(data)
    before = _snapshot(tmp_path)
    with pytest.raises(exc, match=words):
        call(tmp_path, monkeypatch)
    assert _snapshot(tmp_path) == before, "no file changed"
    assert _temporaries(tmp_path) == [], "no temporary left"


def test_writers_write_through_symbolic_links(tmp_path):
    """A link is kept and the file it names written (a link to a GIF elsewhere stays one)."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for name, write in [
        ("a.txt", lambda p: write_text(p, "new")),
        ("a.gif", lambda p: save_gif(_frames(), p)),
        ("a.png", lambda p: plots.save(_figure(), p)),
    ]:
        target, link = elsewhere / name, tmp_path / name
        target.write_bytes(b"")
        link.symlink_to(target)
        write(link)
        assert link.is_symlink() and link.resolve() == target, name
        assert target.stat().st_size > 0, name
        dangling = tmp_path / ("new-" + name)
        dangling.symlink_to(elsewhere / ("new-" + name))  # a link to a file not there yet
        write(dangling)
        assert dangling.is_symlink() and (elsewhere / ("new-" + name)).stat().st_size > 0
    assert _temporaries(tmp_path) == []


def test_a_merge_into_a_hostile_benchmark_json_is_refused(tmp_path):
    path = tmp_path / "benchmark.json"
    nan = {
        **dict.fromkeys(["sims", "methods", "patterns", "skipped", "runs"], []),
        **{"seeds": 1, "ticks": 40, "baseline_factor": 20, "oracles": {"lite/SL": math.nan}},
    }
    for text, words in [
        ("[" * 100_000 + "]" * 100_000, "not a benchmark result"),
        (json.dumps(nan), "not a benchmark result .NaN is not a finite number"),
        (json.dumps({"sims": 1}), "not a benchmark result"),
        (
            json.dumps(
                {
                    **dict.fromkeys(["sims", "methods", "patterns", "skipped"], []),
                    "seeds": 1,
                    "ticks": 40,
                    "baseline_factor": 20,
                    "oracles": {},
                    "runs": [3],
                }
            ),
            "run 3",
        ),
    ]:
        path.write_text(text)
        with pytest.raises(ValueError, match=words):
            previous_result(tmp_path, 40, 20)


# --- valid input still works -------------------------------------------------------------
@pytest.mark.parametrize("seed", [None, 0, np.int64(3), 2**32 - 1])
def test_valid_seeds_reset(env, seed):
    obs, info = env.reset(seed=seed)
    assert obs.tolist() == [0, 0] and info["tick"] == 0


@pytest.mark.parametrize("sim", SIMS)
def test_valid_options_still_run_and_render(sim):
    e = make_env(sim, render_mode="rgb_array", render_size=(16, 12), max_ticks=2)
    e.reset(seed=None)
    assert e.render().shape == (12, 16, 3)
    assert e.step(ZEROS)[3] is False and e.step(ZEROS)[3] is True  # truncated at max_ticks
    e.close()
    make_env(sim, max_ticks=10**8).close()  # the env keeps no history: no memory bound
    e2 = make_env(sim, max_ticks=None, max_cycle_ticks=np.int64(5))
    assert e2.reset(seed=0)[0].tolist() == [0, 0]
    e2.close()


def test_valid_writers_write_whole_files(tmp_path):
    plots.save(_figure(), tmp_path / "f.png")
    assert (tmp_path / "f.png").read_bytes().startswith(b"\x89PNG")
    gif = tmp_path / "a.gif"
    save_gif(_frames(), gif)
    first = gif.read_bytes()
    save_gif(_frames(4), gif, fps=2)  # over an older GIF
    assert first.startswith(b"GIF8") and gif.read_bytes() != first
    (tmp_path / "empty.gif").touch()
    save_gif(_frames(), tmp_path / "empty.gif")
    assert _temporaries(tmp_path) == []


def test_valid_short_runs_still_run():
    res = train(make_env("lite"), _net(), 6, seed=np.int64(1), eval_every=0)
    assert res.ticks == 6 and res.seed == 1
    run = play(make_env("lite"), "walk", 2, seed=0)
    assert run.ticks == 8
    dash = _dash(seed=0)
    assert dash.run(4, update_every=2).ticks == 4
