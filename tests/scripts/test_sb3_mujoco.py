"""benchmarks/sb3_mujoco.py: the peer runs the same rl-zoo entry as drlzoo's tuned file.

The translation from drlzoo's keys to SB3's arguments is what makes the side-by-side table
a comparison of implementations rather than of settings, so it is checked key by key, and
a key it does not know must stop the script instead of being dropped."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from benchmarks import sb3_mujoco  # noqa: E402

MUJOCO = ["HalfCheetah", "Hopper", "Walker2d", "Ant", "Swimmer", "Humanoid"]


@pytest.mark.parametrize("env", MUJOCO)
def test_every_tuned_ppo_value_reaches_sb3_under_its_sb3_name(env: str) -> None:
    cfg = OmegaConf.load(ROOT / "configs" / "tuned" / f"ppo_{env}.yaml").algo
    kwargs, norm, n_envs = sb3_mujoco.sb3_kwargs("ppo", env)
    assert n_envs == cfg.get("num_envs", 1)
    for ours, theirs in sb3_mujoco._SAME_KEYS.items():
        if ours in cfg:
            assert kwargs[theirs] == cfg[ours], ours
    policy = kwargs.get("policy_kwargs", {})
    if "hidden_sizes" in cfg:
        assert policy["net_arch"] == {"pi": list(cfg.hidden_sizes),
                                      "vf": list(cfg.hidden_sizes)}
    for key in ("log_std_init", "ortho_init"):
        assert policy.get(key) == cfg.get(key)
    if "activation" in cfg:
        assert policy["activation_fn"].__name__.lower() == cfg.activation
    else:
        assert "activation_fn" not in policy
    assert norm == {"norm_obs": cfg.normalize_obs, "norm_reward": cfg.normalize_reward,
                    "gamma": cfg.get("gamma", 0.99)}


def test_a2c_keeps_sb3_defaults_inside_vecnormalize() -> None:
    kwargs, norm, n_envs = sb3_mujoco.sb3_kwargs("a2c", "HalfCheetah")
    assert kwargs == {"ent_coef": 0.0} and n_envs == 1
    assert norm == {"norm_obs": True, "norm_reward": True, "gamma": 0.99}


@pytest.mark.parametrize("body, message", [
    ("algo:\n  num_envs: 1\n  target_kl: 0.01\n", "keys ['target_kl'] have no SB3 translation"),
    ("algo:\n  lr_schedule: linear\n", "lr_schedule=linear is not translated"),
])
def test_an_untranslated_setting_stops_the_script(tmp_path: Path, body: str, message: str,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "ppo_Toy.yaml").write_text(body)
    monkeypatch.setattr(sb3_mujoco, "TUNED", tmp_path)
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        sb3_mujoco.sb3_kwargs("ppo", "Toy")
    with pytest.raises(ValueError, match=r"no tuned ppo file for env 'Nope'.*\['Toy'\]"):
        sb3_mujoco.sb3_kwargs("ppo", "Nope")


def test_sb3_builds_the_translated_hopper_model() -> None:
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    kwargs, norm, _ = sb3_mujoco.sb3_kwargs("ppo", "Hopper")
    venv = VecNormalize(make_vec_env("Hopper-v5", n_envs=1, seed=0), **norm)
    model = sb3.PPO("MlpPolicy", venv, seed=0, device="cpu", **kwargs)
    assert (model.n_steps, model.batch_size, model.n_epochs) == (512, 32, 5)
    assert model.clip_range(1.0) == 0.2 and model.learning_rate == 9.80828e-05
    assert venv.gamma == 0.999 and venv.norm_obs and venv.norm_reward
    assert float(model.policy.log_std.detach()[0]) == -2.0
    hidden = [m.out_features for m in model.policy.mlp_extractor.policy_net
              if hasattr(m, "out_features")]
    assert hidden == [256, 256]


def test_a_seed_cut_between_evaluations_continues_from_the_last_one(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    import json
    import signal
    import subprocess
    import time

    cmd = [sys.executable, str(ROOT / "benchmarks" / "sb3_mujoco.py"), "--algo", "ppo",
           "--env", "Hopper", "--seeds", "0", "--steps", "2048", "--eval-every", "1024",
           "--episodes", "1", "--name", "cut", "--results-dir", str(tmp_path / "results"),
           "--runs-dir", str(tmp_path / "runs")]
    progress = tmp_path / "runs" / "cut" / "ppo_seed0" / "progress.json"
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not progress.exists():
        assert proc.poll() is None and time.time() < deadline, "no evaluation was saved"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)  # a cut with no warning, between two evaluations
    proc.wait()
    saved = json.loads(progress.read_text())
    assert saved["segments"] == 1 and saved["evals"][0][0] == 1024
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=300)
    assert "continuing at step 1024 (segment 2)" in out.stdout
    rec = json.loads((tmp_path / "results" / "cut_sb3" / "ppo_seed0.json").read_text())
    assert rec["segments"] == 2
    assert [s for s, _ in rec["evals"]] == [1024, 2048]
    assert not progress.parent.exists()  # the finished seed leaves no state behind
    report = (tmp_path / "results" / "cut_sb3.md").read_text()
    assert "SB3 PPO" in report
    assert "| 2 (continued 1×) |" in report  # the report does not pass it off as uncut
