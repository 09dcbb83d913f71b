"""bvr-train-actor --recipe: a tiny recipe end to end on real envs, killed mid-phase and resumed;
the shipped recipe says what the shipped actor's script says; bad recipes fail naming the key."""

import csv
import json
import os
import shlex
import signal
import subprocess
import sys
import time

import pytest

from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.core.flight.policy import load_actor
from bvr_nodes.training.recipe import learning_settings, load_recipe
from bvr_nodes.training.train_actor import main, parse_args

pytestmark = [pytest.mark.unit, pytest.mark.slow]

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TINY = """\
name: tiny
evaluation_cases: 2
defaults: {num_envs: 4, workers: 2, buffer_size: 400, minibatch_size: 200,
           checkpoint_every: 1, heading_shaping: 300.0, init_logstd: -0.5}
phases:
  - {name: first, start: scratch, why: learn, args: {total_timesteps: 800}}
  - {name: longer, start: continue, why: more of it, args: {total_timesteps: 6000,
     altitude_shaping: 100.0}}
  - {name: fine_tune, start: actor, args: {total_timesteps: 800, init_logstd: -1.6}}
"""


def _updates(run_dir):
    with open(os.path.join(run_dir, "progress.csv")) as fh:
        return [int(r["update"]) for r in csv.DictReader(fh)]


def test_tiny_recipe_runs_end_to_end_and_resumes_after_a_kill(tmp_path):
    recipe, out = tmp_path / "tiny.yaml", tmp_path / "out"
    recipe.write_text(TINY)
    cmd = [sys.executable, "-m", "bvr_nodes.training.train_actor", "--recipe", str(recipe),
           "--out-dir", str(out)]
    # Kill the run (its process group: workers too) once the second phase has checkpointed.
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    ckpt = out / "longer" / "checkpoint.pt"
    deadline = time.time() + 300
    while not ckpt.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert ckpt.exists(), "the second phase never checkpointed"
    assert not (out / "longer" / "phase.json").exists(), "killed too late: phase 2 had finished"
    first_done = (out / "first" / "phase.json").read_text()
    first_updates = _updates(out / "first")

    done = subprocess.run(cmd, check=False, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "phase 1/3 first: complete, skipped" in done.stdout
    assert "resumed" in done.stdout  # phase 2 went on from its checkpoint, not from update 1
    assert (out / "first" / "phase.json").read_text() == first_done
    assert _updates(out / "first") == first_updates == [1, 2]
    # The continued phase: phase 1's two updates, then its own up to 15 (6000 / 400), each
    # once, except one redone when the kill fell between the CSV row and the checkpoint.
    updates = _updates(out / "longer")
    assert sorted(set(updates)) == list(range(1, 16)) and len(updates) - 15 <= 1
    assert _updates(out / "fine_tune") == [1, 2]
    assert (out / "fine_tune" / "tb").is_dir()

    meta = json.loads((out / "actor.json").read_text())
    phases = meta["recipe"]["phases"]
    assert [p["phase"] for p in phases] == ["first", "longer", "fine_tune"]
    assert [p["steps"] for p in phases] == [800, 5200, 800]
    assert meta["recipe"]["total_steps"] == 6800 and "altitude_shaping: 100.0" in meta[
        "recipe"]["source"]
    assert phases[1]["settings"]["altitude_shaping"] == 100.0
    assert "flight_checks" in meta["evaluation"] and meta["evaluation"]["cases"] == 2
    assert load_actor(out / "actor.pt").act_deterministic is not None

    # Run again: everything complete, nothing trained.
    again = subprocess.run(cmd, check=False, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and again.stdout.count("complete, skipped") == 3


def test_changed_recipe_does_not_reuse_a_complete_phase(tmp_path):
    recipe, out = tmp_path / "one.yaml", tmp_path / "out"
    recipe.write_text("name: one\nevaluation_cases: 0\ndefaults: {vector: sync, buffer_size: 400,"
                      " minibatch_size: 200}\nphases:\n  - {name: a, start: scratch, args: "
                      "{total_timesteps: 400}}\n")
    assert main(["--recipe", str(recipe), "--out-dir", str(out)]) == 0
    with pytest.raises(SystemExit, match="2"):
        sys.exit(main(["--recipe", str(recipe), "--out-dir", str(out), "--gamma", "0.9"]))


@pytest.mark.parametrize(("text", "message"), [
    ("name: x\nphases: []\n", "no phases"),
    ("name: x\nphases:\n  - {name: a, start: scratch, args: {gama: 0.9}}\n", "unknown key.*gama"),
    ("name: x\nphases:\n  - {name: a, start: continue}\n", "first phase, and only it"),
    ("name: x\nphases:\n  - {name: a, start: scratch, args: {variant: nope}}\n",
     "phase 'a'.*--variant"),
    ("name: x\nphases:\n  - {name: a, start: scratch}\n  - {name: a, start: actor}\n",
     "names must differ"),
    ("name: x\nphses: []\n", "unknown key.*phses"),
])
def test_bad_recipe_names_what_is_wrong(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_recipe(path)


def test_shipped_recipe_is_the_shipped_actors_phases():
    """Every phase learns with the settings the shipped actor's script gives it."""
    script = next((p for p in (os.path.join(ROOT, d, "train_shipped_actor.sh")
                               for d in ("scripts", "experiments")) if os.path.isfile(p)), None)
    if script is None:
        pytest.skip("train_shipped_actor.sh is not in scripts/ or experiments/")
    with open(script) as fh:
        commands = [shlex.split(line)[1:] for line in fh if line.startswith("train --")]
    phases = load_recipe(os.path.join(ROOT, "config", "actor_recipe.yaml")).phase_args()
    assert len(phases) == len(commands) == 10
    for args, argv in zip(phases, commands):
        assert learning_settings(args) == learning_settings(parse_args(argv)), args.run_name


def test_a_run_resumed_after_its_stop_trains_no_further(tmp_path):
    from bvr_nodes.training.ppo import Args, train

    args = Args(total_timesteps=2000, stop_at_step=800, buffer_size=400, minibatch_size=200,
                vector="sync", out_dir=str(tmp_path), run_name="stopped", checkpoint_every=1)
    train(args)
    train(args)  # e.g. a recipe phase killed after its last checkpoint, before phase.json
    assert _updates(tmp_path / "stopped") == [1, 2]
