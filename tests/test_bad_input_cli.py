"""Bad input to the `multiped-lite` command: one line on stderr, status 2, nothing written.

Every case runs `main([...])` in a temporary folder in which the work itself (training,
benchmarks, simulators) is replaced by a trap: a check that came after the work would show
as an "internal error" (status 1) instead of status 2. Unwritable places are paths under a
regular file and /proc, which refuse writes even to root (chmod does not).
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from multiped_lite import cli
from multiped_lite.cli import main
from multiped_lite.config import KIT, config_text
from multiped_lite.limits import MAX_SEED

LONG = "S" * 64  # the largest robot: the shortest longest run


@pytest.fixture
def place(tmp_path, monkeypatch):
    """The current folder (where the default --out goes), holding a regular file, folders (one
    named .gif, one holding a folder named as an artefact), a non-GIF named .gif, bad
    benchmark.json files and symbolic links to a missing folder; the work replaced by a
    trap."""
    (tmp_path / "afile").write_text("not a folder\n")
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir.gif").mkdir()
    (tmp_path / "notes.gif").write_text("my notes, not a picture\n")
    (tmp_path / "res" / "summary.json").mkdir(parents=True)
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "benchmark.json").write_text("[1, 2\n")
    (tmp_path / "nan").mkdir()
    (tmp_path / "nan" / "benchmark.json").write_text(json.dumps(_NAN_RESULT))
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    (tmp_path / "kit.json").write_text(config_text(KIT))
    (tmp_path / "mujoco.json").write_text(json.dumps({"sim": "mujoco"}))
    (tmp_path / "speed.json").write_text(json.dumps({"speed": 3}))
    (tmp_path / "other.json").write_text(json.dumps({"format": "other", "sim": "lite"}))
    (tmp_path / "dangling.gif").symlink_to(tmp_path / "nowhere" / "w.gif")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(cli.DEBUG_VARIABLE, raising=False)

    def trap(*args, **kwargs):
        raise AssertionError("the work started before the arguments were checked")

    for module, name in [
        ("multiped_lite.experiments.reproduction", "reproduce"),
        ("multiped_lite.experiments.adaptation", "adapt"),
        ("multiped_lite.experiments.benchmark", "run_benchmark"),
        ("multiped_lite.env", "make_env"),
        ("multiped_lite.gaits", "play"),
    ]:
        monkeypatch.setattr(f"{module}.{name}", trap)
    return tmp_path


_NAN_RESULT = {
    **dict.fromkeys(["sims", "methods", "patterns", "skipped", "runs"], []),
    **{"seeds": 1, "ticks": 1500, "baseline_factor": 20, "oracles": {"lite/SL": math.nan}},
}


def listing(folder: Path) -> list:
    """Every path under `folder` with its kind, size, modification time and content."""
    out = []
    for p in sorted(folder.rglob("*")):
        st = p.lstat()  # (a symbolic link as itself)
        data = p.read_bytes() if p.is_file() else None
        out.append((str(p.relative_to(folder)), p.is_dir(), st.st_size, st.st_mtime_ns, data))
    return out


CASES = [
    # (id, argv with {tmp} for the folder, words the message must hold)
    ("no-command", [], ["required"]),
    ("unknown-command", ["fly"], ["'fly'"]),
    ("unknown-option", ["walk", "--bogus"], ["--bogus"]),
    # walk
    ("walk-seed-negative", ["walk", "--seed", "-1"], ["--seed", "-1", "4294967295"]),
    ("walk-seed-too-big", ["walk", "--seed", str(MAX_SEED + 1)], ["--seed", str(MAX_SEED + 1)]),
    ("walk-seed-not-a-number", ["walk", "--seed", "1.5"], ["--seed", "'1.5'"]),
    ("walk-cycles-zero", ["walk", "--cycles", "0"], ["--cycles", "'0'"]),
    ("walk-cycles-huge", ["walk", "--cycles", "1000000000000"], ["--cycles", "1000000000000"]),
    ("walk-cycles-long-robot", ["walk", "--pattern", LONG, "--cycles", "300000"], ["300000"]),
    ("walk-unknown-sim", ["walk", "--sim", "mujoco"], ["'mujoco'"]),
    ("walk-unknown-gait", ["walk", "--gait", "hop"], ["'hop'"]),
    ("walk-bad-pattern", ["walk", "--pattern", "SXL"], ["--pattern", "'SXL'"]),
    ("walk-empty-pattern", ["walk", "--pattern", ""], ["--pattern", "''"]),
    ("walk-pattern-too-long", ["walk", "--pattern", LONG + "L"], ["--pattern", "65 modules"]),
    (
        "walk-gif-too-many-frames",
        ["walk", "--cycles", "300", "--gif", "{tmp}/w.gif"],
        ["--cycles 300", "--gif", "291"],
    ),
    ("walk-gif-folder-missing", ["walk", "--gif", "{tmp}/nope/w.gif"], ["nope", "missing"]),
    ("walk-gif-under-a-file", ["walk", "--gif", "{tmp}/afile/w.gif"], ["afile/w.gif"]),
    ("walk-gif-unwritable", ["walk", "--gif", "/proc/w.gif"], ["/proc/w.gif"]),
    ("walk-gif-unwritable-folder", ["walk", "--gif", "/proc/self/w.gif"], ["/proc/self/w.gif"]),
    ("walk-gif-onto-a-folder", ["walk", "--gif", "{tmp}/adir"], ["adir", "is a folder"]),
    ("walk-gif-onto-a-gif-folder", ["walk", "--gif", "{tmp}/adir.gif"], ["adir.gif", "folder"]),
    ("walk-gif-empty", ["walk", "--gif", " "], ["--gif", "' '"]),
    ("walk-gif-not-gif-name", ["walk", "--gif", "{tmp}/w.png"], ["w.png", ".gif"]),
    ("walk-gif-onto-a-non-gif", ["walk", "--gif", "{tmp}/notes.gif"], ["notes.gif", "not a GIF"]),
    (
        "walk-gif-link-to-missing-folder",
        ["walk", "--gif", "{tmp}/dangling.gif"],
        ["dangling.gif", "symbolic link to a missing folder"],
    ),
    # reproduce
    ("reproduce-seed-negative", ["reproduce", "--seed", "-1"], ["--seed", "-1"]),
    ("reproduce-seed-too-big", ["reproduce", "--seed", "99999999999"], ["99999999999"]),
    ("reproduce-ticks-huge", ["reproduce", "--ticks", "99999999999999"], ["99999999999999"]),
    ("reproduce-ticks-zero", ["reproduce", "--ticks", "0"], ["--ticks", "'0'"]),
    (
        "reproduce-ticks-long-robot",
        ["reproduce", "--pattern", LONG, "--ticks", "2000000"],
        ["2000000", "64 modules"],
    ),
    ("reproduce-unknown-sim", ["reproduce", "--sim", "gazebo"], ["'gazebo'"]),
    ("reproduce-unknown-variant", ["reproduce", "--variant", "best"], ["'best'"]),
    ("reproduce-bad-pattern", ["reproduce", "--pattern", "slsl"], ["'slsl'"]),
    ("reproduce-out-empty", ["reproduce", "--out", ""], ["--out", "''"]),
    ("reproduce-out-a-file", ["reproduce", "--out", "{tmp}/afile"], ["afile", "not a folder"]),
    ("reproduce-out-under-a-file", ["reproduce", "--out", "{tmp}/afile/sub"], ["afile/sub"]),
    ("reproduce-out-holds-a-folder", ["reproduce", "--out", "{tmp}/res"], ["summary.json"]),
    ("reproduce-out-unwritable-folder", ["reproduce", "--out", "/proc/self"], ["/proc/self"]),
    ("reproduce-out-unwritable", ["reproduce", "--out", "/proc/multiped"], ["/proc/multiped"]),
    (
        "reproduce-out-dangling-link",
        ["reproduce", "--out", "{tmp}/dangling"],
        ["dangling", "symbolic link to a missing folder", "nowhere"],
    ),
    (
        "reproduce-out-under-dangling-link",
        ["reproduce", "--out", "{tmp}/dangling/sub"],
        ["dangling/sub", "symbolic link to a missing folder"],
    ),
    ("reproduce-config-missing", ["reproduce", "--config", "{tmp}/no.json"], ["no.json"]),
    (
        "reproduce-config-not-json",
        ["reproduce", "--config", "{tmp}/afile"],
        ["afile", "not a configuration"],
    ),
    ("reproduce-config-a-folder", ["reproduce", "--config", "{tmp}/adir"], ["adir"]),
    ("reproduce-config-bad-sim", ["reproduce", "--config", "{tmp}/mujoco.json"], ["'mujoco'"]),
    ("reproduce-config-bad-field", ["reproduce", "--config", "{tmp}/speed.json"], ["'speed'"]),
    ("reproduce-config-format", ["reproduce", "--config", "{tmp}/other.json"], ["'other'"]),
    (
        "reproduce-config-and-variant",
        ["reproduce", "--config", "{tmp}/kit.json", "--variant", "paper"],
        ["--variant paper", "--config"],
    ),
    (
        "reproduce-config-then-bad-seed",
        ["reproduce", "--config", "{tmp}/kit.json", "--seed", "-2"],
        ["--seed", "-2"],
    ),
    # adapt
    ("adapt-config-no-fault", ["adapt", "--config", "{tmp}/kit.json"], ["kit.json", "no fault"]),
    ("adapt-config-bad", ["adapt", "--config", "{tmp}/speed.json"], ["'speed'"]),
    ("adapt-at-negative", ["adapt", "--at", "-1"], ["--at", "-1", "0..2999"]),
    ("adapt-at-end-of-run", ["adapt", "--at", "3000"], ["--at", "3000", "0..2999"]),
    ("adapt-at-after-run", ["adapt", "--ticks", "100", "--at", "500"], ["--at", "500", "0..99"]),
    ("adapt-seed-negative", ["adapt", "--seed", "-5"], ["--seed", "-5"]),
    ("adapt-ticks-huge", ["adapt", "--ticks", "10000000000"], ["10000000000"]),
    ("adapt-fault-empty", ["adapt", "--fault", ""], ["--fault", "''"]),
    ("adapt-fault-only-commas", ["adapt", "--fault", ",,"], ["--fault", "',,'"]),
    ("adapt-fault-kind", ["adapt", "--fault", "melt:4"], ["'melt:4'"]),
    ("adapt-fault-module", ["adapt", "--fault", "reverse:9"], ["'reverse:9'", "1..6"]),
    ("adapt-fault-twice", ["adapt", "--fault", "reverse:4,reverse:4"], ["'reverse:4'"]),
    ("adapt-fault-level", ["adapt", "--fault", "stuck:3:7"], ["'stuck:3:7'"]),
    ("adapt-fault-trailing-comma", ["adapt", "--fault", "reverse:4,"], ["'reverse:4,'", "empty"]),
    ("adapt-fault-leading-comma", ["adapt", "--fault", ",reverse:4"], ["',reverse:4'", "empty"]),
    ("adapt-fault-friction-huge", ["adapt", "--fault", "friction:1e308"], ["1e+308", "100"]),
    ("adapt-unknown-variant", ["adapt", "--variant", "x"], ["'x'"]),
    ("adapt-out-a-file", ["adapt", "--out", "{tmp}/afile"], ["afile", "not a folder"]),
    ("adapt-out-under-a-file", ["adapt", "--out", "{tmp}/afile/sub"], ["afile/sub"]),
    # benchmark
    ("bench-methods-empty", ["benchmark", "--methods", ""], ["--methods", "''", "empty"]),
    ("bench-methods-comma", ["benchmark", "--methods", ","], ["--methods", "','", "empty"]),
    ("bench-methods-commas", ["benchmark", "--methods", " , ,"], ["--methods", "' , ,'"]),
    ("bench-sims-empty", ["benchmark", "--sims", ""], ["--sims", "''"]),
    ("bench-patterns-empty", ["benchmark", "--patterns", ""], ["--patterns", "''"]),
    ("bench-methods-twice", ["benchmark", "--methods", "walk,walk"], ["'walk'", "twice"]),
    ("bench-patterns-twice", ["benchmark", "--patterns", "SL,SLS,SL"], ["'SL'", "twice"]),
    ("bench-sims-twice", ["benchmark", "--sims", "lite,lite"], ["'lite'", "twice"]),
    ("bench-sims-spaces", ["benchmark", "--sims", "lite, bullet"], ["' bullet'", "spaces"]),
    ("bench-methods-extra-comma", ["benchmark", "--methods", "walk,,spi"], ["'walk,,spi'"]),
    ("bench-methods-trailing-comma", ["benchmark", "--methods", "walk,"], ["'walk,'"]),
    ("bench-unknown-method", ["benchmark", "--methods", "spi,dqn"], ["'dqn'"]),
    ("bench-unknown-sim", ["benchmark", "--sims", "lite,mujoco"], ["'mujoco'"]),
    ("bench-bad-pattern", ["benchmark", "--patterns", "SL,SXL"], ["--patterns", "'SXL'"]),
    ("bench-seeds-zero", ["benchmark", "--seeds", "0"], ["--seeds", "'0'"]),
    ("bench-seeds-huge", ["benchmark", "--seeds", "5000000000"], ["--seeds", "5000000000"]),
    ("bench-ticks-huge", ["benchmark", "--ticks", "99999999999"], ["--ticks", "99999999999"]),
    (
        "bench-baseline-budget",
        ["benchmark", "--ticks", "1500", "--baseline-factor", "100000"],
        ["--ticks 1500", "--baseline-factor 100000", "150000000"],
    ),
    ("bench-workers-zero", ["benchmark", "--workers", "0"], ["--workers", "'0'"]),
    ("bench-workers-huge", ["benchmark", "--workers", "100000"], ["--workers", "100000"]),
    (
        "bench-nothing-to-run",
        ["benchmark", "--methods", "q-joint", "--patterns", "SLSLSLSL"],
        ["q-joint", "SLSLSLSL", "nothing to run"],
    ),
    ("bench-out-a-file", ["benchmark", "--out", "{tmp}/afile"], ["afile", "not a folder"]),
    ("bench-out-under-a-file", ["benchmark", "--out", "{tmp}/afile/b"], ["afile/b"]),
    ("bench-out-unwritable", ["benchmark", "--out", "/proc/multiped"], ["/proc/multiped"]),
    ("bench-merge-not-a-result", ["benchmark", "--merge", "--out", "{tmp}/old"], ["old"]),
    ("bench-merge-nan", ["benchmark", "--merge", "--out", "{tmp}/nan"], ["nan", "NaN"]),
    (
        "bench-cluster-and-workers",
        ["benchmark", "--cluster", "tcp://127.0.0.1:1", "--workers", "2"],
        ["--workers 2", "--cluster"],
    ),
    ("bench-cluster-empty", ["benchmark", "--cluster", " "], ["--cluster", "' '"]),
    # config
    ("config-unknown-source", ["config", "fast"], ["'fast'", "kit, paper"]),
    ("config-bad-file", ["config", "{tmp}/speed.json"], ["'speed'"]),
    ("config-set-unknown", ["config", "--set", "speed=3"], ["'speed'"]),
    ("config-set-no-value", ["config", "--set", "alpha"], ["'alpha'", "NAME=VALUE"]),
    ("config-set-bad-value", ["config", "--set", "alpha=2"], ["alpha=2"]),
    ("config-set-bad-env", ["config", "--set", "cycle_rule=often"], ["'often'"]),
    ("config-bad-pattern", ["config", "--pattern", "SX"], ["--pattern", "'SX'"]),
    ("config-at-outside", ["config", "--fault", "reverse:4", "--at", "1500"], ["--at", "1499"]),
    ("config-out-a-folder", ["config", "--out", "{tmp}/adir"], ["adir", "folder"]),
    ("config-out-missing-folder", ["config", "--out", "{tmp}/no/c.json"], ["no/c.json"]),
]


@pytest.mark.parametrize("argv, words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_with_status_2_and_writes_nothing(place, capsys, argv, words):
    argv = [a.replace("{tmp}", str(place)) for a in argv]
    before = listing(place)
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert err.startswith("multiped-lite: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and out == ""
    for w in words:
        assert w.replace("{tmp}", str(place)) in err
    assert listing(place) == before


LONG_CASES = [
    # (id, argv, the start of the value as shown)
    ("pattern", ["walk", "--pattern", "S" * 100_000], "'" + "S" * 60 + "…'"),
    ("bad-pattern", ["walk", "--pattern", "SX" * 50_000], "'" + "SX" * 30 + "…'"),
    ("pattern-item", ["benchmark", "--patterns", "SL," + "SX" * 50_000], "'" + "SX" * 30 + "…'"),
    ("spaced-list", ["benchmark", "--methods", "walk, " * 20_000], "'" + "walk, " * 10 + "…'"),
    ("number", ["walk", "--cycles", "9" * 5000], "'" + "9" * 60 + "…'"),
    ("fault", ["adapt", "--fault", "reverse:" + "4" * 5000], "'reverse:" + "4" * 52 + "…'"),
]


@pytest.mark.parametrize("argv, shown", [c[1:] for c in LONG_CASES], ids=[c[0] for c in LONG_CASES])
def test_a_long_value_is_shortened_in_the_message(place, capsys, argv, shown):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and len(err) < 400, err[:400]
    assert shown in err


def test_an_out_folder_the_cli_created_is_removed_when_it_is_not_writable(place, monkeypatch):
    def refuse(folder):
        raise PermissionError(13, "Permission denied")

    import multiped_lite.files as files

    monkeypatch.setattr(files, "check_writable", refuse)
    before = listing(place)
    assert main(["reproduce", "--out", str(place / "new" / "deeper")]) == 2
    assert listing(place) == before


# --- valid input still reaches the work, unchanged


def test_valid_reproduce_creates_out_and_passes_the_arguments(place, monkeypatch, capsys):
    got = {}

    def reproduce(*args, **kwargs):
        got.update(args=args, kwargs=kwargs)
        (kwargs["out"] / "summary.json").write_text("{}")
        return {
            "oracle_bl_per_s": 0.15,
            "final_bl_per_s": 0.09,
            "fraction_of_oracle": 0.6,
            "ticks_to_85pct": None,
            "rules_general": 3,
            "rules_specific": {},
            "controller_ms_per_tick": 0.1,
        }

    monkeypatch.setattr("multiped_lite.experiments.reproduction.reproduce", reproduce)
    argv = ["reproduce", "--seed", str(MAX_SEED), "--ticks", "20", "--out", "new/out"]
    assert main(argv) == 0
    assert got["args"] == () and got["kwargs"]["config"] == KIT.replace(seed=MAX_SEED, ticks=20)
    assert got["kwargs"]["out"] == Path("new/out")
    assert sorted(p.name for p in (place / "new" / "out").iterdir()) == ["summary.json"]
    out = capsys.readouterr().out
    assert "60% of the oracle" in out
    assert "85% of the oracle not reached" in out and "specific: none" in out


def test_reproduce_and_adapt_print_rule_counts_as_text(place, monkeypatch, capsys):
    specific = {"type": {"S": 2}, "module": {"4": 1}}
    summary = {
        "oracle_bl_per_s": 0.15,
        "final_bl_per_s": 0.09,
        "fraction_of_oracle": 0.6,
        "ticks_to_85pct": 350,
        "rules_general": 3,
        "rules_specific": specific,
        "controller_ms_per_tick": 0.1,
    }
    monkeypatch.setattr("multiped_lite.experiments.reproduction.reproduce", lambda *a, **k: summary)
    assert main(["reproduce", "--ticks", "20", "--out", "r"]) == 0
    out = capsys.readouterr().out
    assert "85% of the oracle from tick 350" in out
    assert "specific: 2 for type S, 1 for module 4;" in out and "{" not in out
    adapted = {
        "oracle_healthy_bl_per_s": 0.15,
        "oracle_faulty_bl_per_s": 0.1,
        "fraction_before": 0.9,
        "fraction_just_after": 0.2,
        "fraction_after": None,
        "recovery_ticks": None,
        "specific_rules_for_fault_module": 1,
        "specific_rules_elsewhere": 0,
        "rules_after_fault": {"general": 0, "type": {}, "module": {"4": 1}},
        "kept_apart": [],
    }
    monkeypatch.setattr("multiped_lite.experiments.adaptation.adapt", lambda *a, **k: adapted)
    assert main(["adapt", "--ticks", "20", "--at", "10", "--out", "a"]) == 0
    out = capsys.readouterr().out
    assert "all: 1 for module 4" in out and "{" not in out


def test_valid_benchmark_passes_lists(place, monkeypatch, capsys):
    got = {}

    def run_benchmark(*args, **kwargs):
        got.update(args=args, kwargs=kwargs)
        return {"summary": [], "skipped": []}

    monkeypatch.setattr("multiped_lite.experiments.benchmark.run_benchmark", run_benchmark)
    argv = ["benchmark", "--sims", "lite,bullet", "--methods", "spi,walk", "--patterns", "SL,LS"]
    assert main([*argv, "--seeds", "2", "--workers", "1", "--out", "b"]) == 0
    from multiped_lite.experiments import BenchmarkPlan

    plan = BenchmarkPlan(("lite", "bullet"), ("spi", "walk"), ("SL", "LS"), seeds=2)
    assert got["args"] == (plan,) and (plan.ticks, plan.baseline_factor) == (1500, 20)
    assert got["kwargs"] == {"workers": 1, "out": Path("b"), "merge": False, "cluster": None}


@pytest.mark.parametrize("gif", ["walk.gif", "WALK.GIF", "again.gif"])
def test_valid_walk_gif_writes_and_overwrites_a_gif(tmp_path, gif, capsys):
    from PIL import Image

    path = tmp_path / gif
    if gif == "again.gif":
        Image.new("RGB", (4, 4)).save(path)  # an existing GIF is replaced
    assert main(["walk", "--sim", "bullet", "--cycles", "1", "--gif", str(path)]) == 0
    with Image.open(path) as im:
        assert im.n_frames == 5 and im.size == (320, 240)
    assert sorted(p.name for p in tmp_path.iterdir()) == [gif]


# --- what main() makes of the package's errors and of bugs


@pytest.mark.parametrize(
    "error, status, words",
    [
        (ValueError("ticks=7 is wrong"), 2, "error: ticks=7 is wrong"),
        (TypeError("seed=True must be an integer"), 2, "error: seed=True"),
        (PermissionError(13, "Permission denied", "x.json"), 2, "error: [Errno 13]"),
        (MemoryError(), 2, "error: MemoryError"),
        (ValueError("two\nlines"), 2, "error: two lines"),
        (RuntimeError("oops"), 1, "internal error (RuntimeError: oops): please report"),
        (KeyError("sim"), 1, "internal error (KeyError: 'sim')"),
    ],
    ids=["value", "type", "permission", "memory", "two-lines", "bug", "key"],
)
def test_main_turns_every_error_into_one_line(monkeypatch, capsys, error, status, words):
    def fail(args):
        raise error

    monkeypatch.setitem(cli.COMMANDS, "walk", fail)
    monkeypatch.delenv(cli.DEBUG_VARIABLE, raising=False)
    assert main(["walk"]) == status
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("error, status", [(RuntimeError("oops"), 1), (ValueError("oops"), 2)])
def test_debug_variable_shows_the_traceback(monkeypatch, capsys, error, status):
    def fail(args):
        raise error

    monkeypatch.setitem(cli.COMMANDS, "walk", fail)
    monkeypatch.setenv(cli.DEBUG_VARIABLE, "1")
    assert main(["walk"]) == status
    err = capsys.readouterr().err
    assert "Traceback" in err and f"{type(error).__name__}: oops" in err
    assert err.splitlines()[-1].startswith("multiped-lite: ")


def test_interrupt_is_130_and_help_version_still_work(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setitem(cli.COMMANDS, "walk", interrupted)
    assert main(["walk"]) == 130
    for flag in (["--help"], ["--version"], ["walk", "--help"]):
        with pytest.raises(SystemExit) as e:
            main(flag)
        assert e.value.code == 0
    assert "multiped-lite" in capsys.readouterr().out


def test_the_installed_command_prints_no_traceback(tmp_path):
    exe = Path(sys.executable).with_name("multiped-lite")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "multiped_lite.cli"]
    (tmp_path / "afile").write_text("x")
    for argv, word in [
        (["walk", "--seed", "-1"], "-1"),
        (["reproduce", "--ticks", "99999999999999", "--out", "afile/x"], "99999999999999"),
        (["benchmark", "--methods", ","], "','"),
    ]:
        res = subprocess.run(cmd + argv, capture_output=True, text=True, cwd=tmp_path, timeout=60)
        assert res.returncode == 2, res.stderr
        assert "Traceback" not in res.stderr and word in res.stderr
        assert res.stderr.count("\n") == 1 and res.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
