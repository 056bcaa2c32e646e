"""Zoo hyperparameters: the safe expression parser (no eval), file reading and preprocessing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from agents.errors import ConfigError
from agents.expressions import ACTIVATIONS, MAX_LENGTH, OPTIMIZERS, parse_expression
from agents.hyperparams import (
    EXPRESSION_KEYS,
    LinearSchedule,
    load_hyperparams,
    preprocess_hyperparams,
)

torch = pytest.importorskip("torch")
nn = torch.nn

ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------------ accepted forms
@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("dict(norm_obs=True, norm_reward=False)", {"norm_obs": True, "norm_reward": False}),
        ("{'norm_obs': True, 'norm_reward': False}", {"norm_obs": True, "norm_reward": False}),
        ("dict(net_arch=[64, 64])", {"net_arch": [64, 64]}),
        ("dict(net_arch=dict(pi=[64], vf=[32]))", {"net_arch": {"pi": [64], "vf": [32]}}),
        ("dict(log_std_init=-2.5, ortho_init=False)", {"log_std_init": -2.5, "ortho_init": False}),
        ("dict(x=+3, y=-1e-5, z=None)", {"x": 3, "y": -1e-5, "z": None}),
        ("[1, 'episode']", [1, "episode"]),
        ("(1, 'step')", (1, "step")),
        ("'auto'", "auto"),
        ("0.99", 0.99),
        ("True", True),
        ("  dict(a=1)  ", {"a": 1}),
        ("dict()", {}),
    ],
)
def test_plain_values_parse(text: str, expected: Any) -> None:
    assert parse_expression(text, "k") == expected


def test_activation_and_optimizer_names_resolve_to_torch_classes() -> None:
    value = parse_expression(
        "dict(activation_fn=nn.ReLU, optimizer_class=th.optim.AdamW, other=torch.nn.Tanh)", "pk"
    )
    assert value == {
        "activation_fn": nn.ReLU,
        "optimizer_class": torch.optim.AdamW,
        "other": nn.Tanh,
    }
    for name in ACTIVATIONS:
        assert parse_expression(f"nn.{name}", "k") is getattr(nn, name)
    for name in OPTIMIZERS:
        assert parse_expression(f"th.optim.{name}", "k") is getattr(torch.optim, name)


def test_rmsprop_tf_like_is_sb3s_class() -> None:
    from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

    value = parse_expression(
        "dict(optimizer_class=RMSpropTFLike, optimizer_kwargs=dict(eps=1e-5))", "pk"
    )
    assert value == {"optimizer_class": RMSpropTFLike, "optimizer_kwargs": {"eps": 1e-5}}


# ------------------------------------------------------------------------- escapes are refused
PAYLOADS = [
    "().__class__.__bases__[0].__subclasses__()",
    "__import__('os').system('touch /tmp/releq_pwned')",
    "[c for c in ().__class__.__base__.__subclasses__()]",
    "(lambda: 1)()",
    "lambda: 0",
    "nn.Module.__subclasses__()",
    "nn.ReLU.__init__.__globals__",
    "th.os.system('id')",
    "torch.load",
    "th.optim.Adam.__dict__",
    "f'{1}'",
    "dict(a=[x for x in range(3)])",
    "{x: 1 for x in 'ab'}",
    "{1, 2}",
    "(x for x in [])",
    "open('/etc/passwd').read()",
    "getattr(nn, 'ReLU')",
    "dict(**{'a': 1})",
    "{**{'a': 1}}",
    "dict([('a', 1)])",
    "1 + 2",
    "[64] * 2",
    "not True",
    "a if True else b",
    "nn.ReLU()",
    "x[0]",
    "'abc'[0]",
    "exec",
    "eval('1')",
    "globals()",
    "(a := 1)",
    "b'bytes'",
    "1j",
    "...",
    "dict(a=nn.Linear)",
    "dict(a=th.nn.functional.relu)",
    "-'a'",
    "1e999",
    "-float('nan')",
]


@pytest.mark.parametrize("payload", PAYLOADS)
def test_escape_payloads_are_refused_naming_the_key(payload: str) -> None:
    with pytest.raises(ConfigError, match="policy_kwargs"):
        parse_expression(payload, "policy_kwargs")
    assert not Path("/tmp/releq_pwned").exists()


@pytest.mark.parametrize("text", ["dict(a=", "))", "", "1 2", "import os", "x = 1"])
def test_syntax_errors_name_the_key(text: str) -> None:
    with pytest.raises(ConfigError, match="'normalize'"):
        parse_expression(text, "normalize")


def test_size_limits() -> None:
    with pytest.raises(ConfigError, match="longer than"):
        parse_expression("[" + "1, " * MAX_LENGTH + "]", "k")
    with pytest.raises(ConfigError, match="nested deeper|cannot parse"):
        parse_expression("[" * 100 + "]" * 100, "k")
    with pytest.raises(ConfigError, match="expected a string"):
        parse_expression(3, "k")  # type: ignore[arg-type]


# --------------------------------------------------------------- the zoo's own hyperparameters
ZOO_DIR = None
try:
    import rl_zoo3

    ZOO_DIR = Path(rl_zoo3.__file__).parent / "hyperparams"
except ImportError:  # pragma: no cover - the zoo extra
    pass

#: Keys the zoo evaluates as Python (rl_zoo3.exp_manager._preprocess_hyperparams and friends).
ZOO_STRING_KEYS = ("policy_kwargs", "replay_buffer_kwargs", "normalize", "env_kwargs")
#: Names the zoo's files use that need the zoo's own namespace and are refused, with the reason.
DOCUMENTED_REFUSALS = {
    # sb3_contrib / zoo classes that are not part of releq train
    "HerReplayBuffer": "replay_buffer_class is not supported",
}


def _zoo_entries() -> list[tuple[str, str, str, Any]]:
    if ZOO_DIR is None:
        return []
    out = []
    for file in sorted(ZOO_DIR.glob("*.yml")):
        data = yaml.safe_load(file.read_text())
        for env_id, entry in (data or {}).items():
            if not isinstance(entry, dict):
                continue
            for key in ZOO_STRING_KEYS:
                value = entry.get(key)
                if isinstance(value, str):
                    out.append((file.name, env_id, key, value))
    return out


ZOO_VALUES = _zoo_entries()


@pytest.mark.skipif(ZOO_DIR is None, reason="rl_zoo3 (zoo extra) not installed")
def test_the_zoo_files_use_string_values() -> None:
    assert len(ZOO_VALUES) > 100  # the sweep below covers a real sample


@pytest.mark.skipif(ZOO_DIR is None, reason="rl_zoo3 (zoo extra) not installed")
@pytest.mark.parametrize(("file", "env_id", "key", "text"), ZOO_VALUES)
def test_every_zoo_string_value_parses(file: str, env_id: str, key: str, text: str) -> None:
    value = parse_expression(text, key)
    assert isinstance(value, (dict, bool)), (file, env_id, key, text)


@pytest.mark.skipif(ZOO_DIR is None, reason="rl_zoo3 (zoo extra) not installed")
def test_zoo_entries_preprocess_or_are_refused_for_a_documented_reason() -> None:
    from agents.hyperparams import UNSUPPORTED_KEYS

    refused: dict[str, int] = {}
    accepted = 0
    for file in sorted(ZOO_DIR.glob("*.yml")):  # type: ignore[union-attr]
        for env_id, entry in (yaml.safe_load(file.read_text()) or {}).items():
            if not isinstance(entry, dict):
                continue
            try:
                preprocess_hyperparams(entry, n_actions=2)
                accepted += 1
            except ConfigError as error:
                message = str(error)
                reason = next((k for k in UNSUPPORTED_KEYS if repr(k) in message), None)
                assert reason is not None, (file.name, env_id, message)
                refused[reason] = refused.get(reason, 0) + 1
    assert accepted > 200
    assert set(refused) <= set(UNSUPPORTED_KEYS)


# ----------------------------------------------------------------------------- preprocessing
def test_our_packaged_files_preprocess() -> None:
    for algo in ("ppo", "sac", "td3", "a2c"):
        file = ROOT / "experiments" / "hyperparams" / f"{algo}.yml"
        if not file.is_file():
            continue
        for env_id in yaml.safe_load(file.read_text()):
            hp = preprocess_hyperparams(load_hyperparams(file, env_id), n_actions=3)
            assert hp.n_envs >= 1 and hp.n_timesteps >= 1
            for key in EXPRESSION_KEYS:
                assert not isinstance(hp.algo_kwargs.get(key), str)


def test_preprocess_roles() -> None:
    hp = preprocess_hyperparams(
        {
            "n_timesteps": 2e5,
            "n_envs": 4,
            "normalize": "dict(norm_obs=True, norm_reward=False)",
            "gamma": 0.98,
            "env_kwargs": "dict(duration=10.0)",
            "policy_kwargs": "dict(net_arch=[8], activation_fn=nn.Tanh)",
            "learning_rate": "lin_3e-4",
            "train_freq": [1, "episode"],
        }
    )
    assert hp.n_timesteps == 200_000 and hp.n_envs == 4 and hp.normalize
    assert hp.normalize_kwargs == {"norm_obs": True, "norm_reward": False, "gamma": 0.98}
    assert hp.env_kwargs == {"duration": 10.0}
    assert hp.algo_kwargs["policy_kwargs"] == {"net_arch": [8], "activation_fn": nn.Tanh}
    schedule = hp.algo_kwargs["learning_rate"]
    assert isinstance(schedule, LinearSchedule) and schedule(0.5) == pytest.approx(1.5e-4)
    assert hp.algo_kwargs["train_freq"] == (1, "episode")
    assert preprocess_hyperparams({"normalize": "False"}).normalize is False


@pytest.mark.parametrize(
    ("entry", "key"),
    [
        ({"policy_kwargs": "__import__('os').system('id')"}, "policy_kwargs"),
        ({"replay_buffer_kwargs": "().__class__"}, "replay_buffer_kwargs"),
        ({"normalize": "().__class__.__bases__[0].__subclasses__()"}, "normalize"),
        ({"normalize": "[1]"}, "normalize"),
        ({"normalize": 3}, "normalize"),
        ({"env_kwargs": "lambda: 1"}, "env_kwargs"),
        ({"env_kwargs": "[1, 2]"}, "env_kwargs"),
        ({"policy_kwargs": "[64, 64]"}, "policy_kwargs"),
        ({"learning_rate": "lin_abc"}, "learning_rate"),
        ({"learning_rate": "lin_-1"}, "learning_rate"),
        ({"clip_range": "cos_0.2"}, "clip_range"),
        ({"n_envs": 0}, "n_envs"),
        ({"n_envs": "2x"}, "n_envs"),
        ({"n_envs": True}, "n_envs"),
        ({"n_timesteps": float("inf")}, "n_timesteps"),
        ({"n_timesteps": 10.5}, "n_timesteps"),
        ({"policy": 3}, "policy"),
        ({"noise_type": "pink"}, "noise_type"),
        ({"noise_type": "normal", "noise_std": "x"}, "noise_std"),
        ({"frame_stack": 4}, "frame_stack"),
        ({"replay_buffer_class": "HerReplayBuffer"}, "replay_buffer_class"),
    ],
)
def test_bad_entries_name_the_key(entry: dict[str, Any], key: str) -> None:
    with pytest.raises(ConfigError, match=repr(key)):
        preprocess_hyperparams(entry, n_actions=2)


def test_load_hyperparams_needs_a_file_and_names_it(tmp_path: Path) -> None:
    file = tmp_path / "ppo.yml"
    file.write_text("ReleqSatellite-v0: {n_envs: 2}\n")
    assert load_hyperparams(file, "ReleqSatellite-v0") == {"n_envs": 2}
    with pytest.raises(ConfigError, match="no hyperparameters for 'Other-v0'"):
        load_hyperparams(file, "Other-v0")
    with pytest.raises(ConfigError, match="missing.yml"):
        load_hyperparams(tmp_path / "missing.yml", "ReleqSatellite-v0")
    file.write_text("ReleqSatellite-v0: [1, 2]\n")
    with pytest.raises(ConfigError, match="must be a mapping"):
        load_hyperparams(file, "ReleqSatellite-v0")
    file.write_text("a: b: c\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_hyperparams(file, "a")
