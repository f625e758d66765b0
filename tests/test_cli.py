"""The `multiped-lite` command."""

import json
import subprocess
import sys

import pytest

from multiped_lite.cli import main


def test_walk_json_in_a_fresh_process_is_clean_json():
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "multiped_lite.cli",
            "walk",
            "--sim",
            "bullet",
            "--gait",
            "walk",
            "--cycles",
            "3",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    out = json.loads(res.stdout)  # nothing else on stdout (PyBullet's banners are silenced)
    for key in [
        "sim",
        "gait",
        "cycles",
        "ticks",
        "forward_m",
        "body_length_m",
        "bl_per_cycle",
        "bl_per_s",
        "yaw_deg",
    ]:
        assert key in out
    assert out["sim"] == "bullet" and out["cycles"] == 3 and out["ticks"] == 12
    assert out["bl_per_cycle"] > 0.05


def test_walk_writes_a_gif(tmp_path, capsys):
    from PIL import Image

    gif = tmp_path / "walk.gif"
    assert main(["walk", "--sim", "bullet", "--cycles", "2", "--gif", str(gif)]) == 0
    assert "wrote" in capsys.readouterr().out
    with Image.open(gif) as im:
        assert im.n_frames == 9 and im.size == (320, 240)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["walk", "--sim", "mujoco"], "unknown simulator 'mujoco'"),
        (["walk", "--sim", "bullet", "--gait", "hop"], "unknown gait 'hop'"),
        (["walk", "--cycles", "-2"], "--cycles"),
        (["walk", "--cycles", "ten"], "--cycles"),
        (["walk", "--seed", "x"], "--seed"),
        (["walk", "--sim", "bullet", "--pattern", "SXL"], "pattern"),
        (["walk", "--gif", "/no/such/folder/a.gif"], "missing"),
        (["fly"], "invalid choice"),
        ([], "required"),
    ],
)
def test_errors_are_one_line_with_status_2(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err
    assert err.count("\n") == 1 and "Traceback" not in err


def _experiment_of(argv: list[str]):
    from multiped_lite.cli import _experiment, build_parser

    return _experiment(build_parser().parse_args(argv))


def test_the_flags_of_every_run_command_make_one_experiment(tmp_path):
    from multiped_lite.config import KIT, PAPER, write_config
    from multiped_lite.experiments.adaptation import DEFAULT

    assert _experiment_of(["reproduce"]) == KIT
    assert _experiment_of(["reproduce", "--variant", "paper", "--seed", "4"]) == PAPER.replace(
        seed=4
    )
    assert _experiment_of(["adapt"]) == DEFAULT
    got = _experiment_of(["adapt", "--pattern", "SL", "--fault", "reverse:2", "--at", "9"])
    assert got == KIT.replace(pattern="SL", ticks=3000, faults={9: ["reverse:2"]})
    path = tmp_path / "c.json"
    write_config(path, KIT.replace(ticks=100, faults={50: ["stuck:1:0"]}))
    assert _experiment_of(["adapt", "--config", str(path), "--at", "20"]).faults == (
        (20, ("stuck:1:0",)),
    )
    got = _experiment_of(["config", "paper", "--ticks", "30", "--set", "alpha=0.1"])
    assert got == PAPER.replace(ticks=30, learner={"alpha": 0.1})


def test_the_benchmark_flags_make_one_plan():
    from multiped_lite.cli import _plan, build_parser
    from multiped_lite.experiments import BenchmarkPlan

    args = build_parser().parse_args(["benchmark", "--methods", "spi,walk", "--seeds", "3"])
    assert _plan(args) == BenchmarkPlan(methods=("spi", "walk"), seeds=3)
    args = build_parser().parse_args(["benchmark", "--seeds", "1001"])
    with pytest.raises(ValueError, match="--seeds=1001 must be an integer in 1..1000"):
        _plan(args)
