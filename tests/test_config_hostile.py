"""Hostile configuration: any TOML/YAML file and any ``--set`` give a Config whose numbers are
all finite, or one UserError line."""

from __future__ import annotations

import math
import time

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import BaseModel
from user_errors import result_or_user_error

from slam_uav.config import Config, load_config
from slam_uav.errors import UserError


def _field_paths(model: type[BaseModel], prefix: str = "") -> list[str]:
    out = []
    for name, info in model.model_fields.items():
        kind = info.annotation
        if isinstance(kind, type) and issubclass(kind, BaseModel):
            out += _field_paths(kind, f"{prefix}{name}.")
        else:
            out.append(f"{prefix}{name}")
    return out


FIELDS = _field_paths(Config)


def _numbers(node):
    if isinstance(node, dict):
        for v in node.values():
            yield from _numbers(v)
    elif isinstance(node, list | tuple):
        for v in node:
            yield from _numbers(v)
    elif isinstance(node, float):
        yield node


def _check(got) -> None:
    if isinstance(got, Config):
        assert all(math.isfinite(v) for v in _numbers(got.model_dump())), got


hostile_text = st.one_of(
    st.sampled_from(
        [
            ".nan",
            ".inf",
            "-.inf",
            "1e400",
            "1.0e400",
            "-1.0e308",
            "1e-400",
            "9" * 50,
            "[1, 2",
            "{a: 1}",
            "~",
            "''",
            "!!binary aGk=",
            "&a [*a]",
            "true",
            "0x10",
            "1_000",
            "2026-01-01",
        ]
    ),  # fmt: skip
    st.text(max_size=12),
)


@settings(max_examples=120)
@given(key=st.sampled_from(FIELDS), value=hostile_text)
def test_any_set_override(key, value):
    _check(result_or_user_error(load_config, None, [f"{key}={value}"]))


@settings(max_examples=40)
@given(text=st.text(max_size=40))
def test_any_set_text(text):
    _check(result_or_user_error(load_config, None, [text]))


@settings(max_examples=40)
@given(data=st.binary(max_size=200), suffix=st.sampled_from([".toml", ".yaml"]))
def test_random_file_bytes(tmp_path, data, suffix):
    path = tmp_path / f"c{suffix}"
    path.write_bytes(data)
    _check(result_or_user_error(load_config, path))


@settings(max_examples=80)
@given(key=st.sampled_from(FIELDS), value=hostile_text)
def test_any_value_in_a_yaml_file(tmp_path, key, value):
    *sections, name = key.split(".")
    text = "".join(f"{'  ' * i}{s}:\n" for i, s in enumerate(sections))
    text += f"{'  ' * len(sections)}{name}: {value}\n"
    path = tmp_path / "c.yaml"
    path.write_text(text)
    _check(result_or_user_error(load_config, path))


@settings(max_examples=60)
@given(key=st.sampled_from(FIELDS), value=hostile_text)
def test_any_value_in_a_toml_file(tmp_path, key, value):
    *sections, name = key.split(".")
    header = f"[{'.'.join(sections)}]\n" if sections else ""
    path = tmp_path / "c.toml"
    path.write_text(f"{header}{name} = {value}\n")
    _check(result_or_user_error(load_config, path))


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("deep.yaml", "[" * 2000),
        ("deep.toml", "a = " + "[" * 2000),
        ("latin1.yaml", "lidar:\n  beams: 5\n# caf\xe9\n"),
    ],
    ids=["deep-yaml", "deep-toml", "latin-1"],
)
def test_unparseable_files_are_one_line(tmp_path, name, text):
    path = tmp_path / name
    path.write_bytes(text.encode("latin-1"))
    assert isinstance(result_or_user_error(load_config, path), UserError)


def _laughs(levels: int = 9) -> str:
    """A YAML document of a few hundred bytes holding 10**levels values once expanded."""
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels)]
    return "\n".join(f"    {line}" for line in lines)


@pytest.mark.parametrize(
    "text",
    [
        f"nav:\n  myplugin:\n{_laughs()}\n",  # a plugin's section is kept as given
        "nav:\n  myplugin:\n    x: &a [*a]\n",  # a list holding itself
    ],
    ids=["billion-laughs", "recursive-alias"],
)
def test_alias_bombs_are_refused_quickly(tmp_path, text):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    t0 = time.perf_counter()
    got = result_or_user_error(load_config, path)
    assert isinstance(got, UserError), got
    assert time.perf_counter() - t0 < 5.0


def test_a_recursive_set_value_is_refused():
    got = result_or_user_error(load_config, None, ["nav.myplugin.x=&a [*a]"])
    assert isinstance(got, UserError)


def test_a_config_that_loads_dumps_to_json():
    """What a sweep hashes (bench/store.py): a plain, finite JSON document."""
    cfg = load_config(None, ["nav.myplugin.x=[1, 2]", "lidar.beams=100"])
    assert yaml.safe_load(cfg.model_dump_json())["nav"]["myplugin"] == {"x": [1, 2]}
