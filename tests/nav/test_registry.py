"""The planner registry: built-ins, entry points of an installed distribution, import paths,
each planner's own config section, its stats, and what a bad plugin is told."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from slam_uav.config import ExploreConfig, TargetConfig, WallConfig, load_config
from slam_uav.errors import UserError
from slam_uav.nav import registry
from slam_uav.nav.explore import ExplorePlanner
from slam_uav.nav.target import TargetPlanner
from slam_uav.nav.wall_follow import WallFollower

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = "examples.random_frontier:RandomFrontierPlanner"


def write_distribution(site: Path, entry_points: dict[str, str], modules: dict[str, str]) -> None:
    """An installed distribution as pip leaves it in site-packages: modules and a dist-info
    folder whose entry_points.txt registers ``entry_points`` in ``slam_uav.planners``."""
    info = site / "demo_planners-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: demo-planners\nVersion: 0.1\n")
    lines = [f"{name} = {target}" for name, target in entry_points.items()]
    (info / "entry_points.txt").write_text("[slam_uav.planners]\n" + "\n".join(lines) + "\n")
    for name, text in modules.items():
        (site / f"{name}.py").write_text(textwrap.dedent(text))


def test_builtins_are_registered():
    entries = registry.registered()
    assert list(entries)[:3] == ["explore", "target", "wall"]
    assert all(entries[n].builtin for n in ("explore", "target", "wall"))
    assert registry.resolve("target") is TargetPlanner
    assert registry.resolve("wall") is WallFollower
    assert registry.resolve("explore") is ExplorePlanner


def test_builtins_keep_their_sections_and_defaults():
    cfg = load_config(None, ["nav.target.speed_mps=0.5"])
    for cls, section, default in (
        (TargetPlanner, cfg.nav.target, TargetConfig),
        (WallFollower, cfg.nav.wall, WallConfig),
        (ExplorePlanner, cfg.nav.explore, ExploreConfig),
    ):
        assert cls.config_type is default
        assert cfg.nav.section(cls.name, cls.config_type) is section
        planner = registry.build(cls, cfg.nav, 1.0, cls.name)
        assert planner.cfg is section
    assert cfg.nav.target.speed_mps == 0.5
    assert cfg.nav.wall == WallConfig() and cfg.nav.explore == ExploreConfig()


def test_builtin_stats_are_the_counters_results_report():
    cfg = load_config()
    keys = {
        cls.name: list(registry.build(cls, cfg.nav, 1.0, cls.name).stats())
        for cls in (TargetPlanner, WallFollower, ExplorePlanner)
    }
    assert keys == {
        "target": [
            "replans",
            "goals_dropped",
            "blacklisted",
            "set_aside",
            "approaches",
            "look_arounds",
            "views",
            "alignment_excursions",
        ],
        "wall": ["escapes", "unstuck"],
        "explore": ["given_up", "escapes"],
    }
    planner = TargetPlanner(TargetConfig(), 1.0)
    planner.plan_ms = [1.0, 2.0, 3.0]
    stats = planner.stats()
    assert stats["plan_ms_median"] == 2.0 and stats["plan_ms_p95"] == pytest.approx(2.9)


def test_import_path_loads_a_class(monkeypatch):
    monkeypatch.chdir(ROOT)  # module:Class is looked up in the current directory first
    cls = registry.resolve(EXAMPLE)
    assert cls.name == "random_frontier"
    assert registry.resolve("slam_uav.nav.target:TargetPlanner") is TargetPlanner


def test_plugin_section_is_validated_against_the_planner(monkeypatch):
    monkeypatch.chdir(ROOT)
    cls = registry.resolve(EXAMPLE)
    cfg = load_config(None, ["nav.random_frontier.speed_mps=0.3", "nav.random_frontier.seed=4"])
    registry.check_sections(cfg.nav, cls)
    planner = registry.build(cls, cfg.nav, 1.2, EXAMPLE)
    assert (planner.cfg.speed_mps, planner.cfg.seed, planner.altitude_m) == (0.3, 4, 1.2)
    assert registry.build(cls, load_config().nav, 1.0, EXAMPLE).cfg == cls.config_type()
    with pytest.raises(UserError, match=r"unknown config key 'nav\.random_frontier\.speedy'"):
        load_config(None, ["nav.random_frontier.speedy=1"]).nav.section(cls.name, cls.config_type)
    with pytest.raises(UserError, match=r"config value nav\.random_frontier\.speed_mps"):
        load_config(None, ["nav.random_frontier.speed_mps=-1"]).nav.section(
            cls.name, cls.config_type
        )
    with pytest.raises(UserError, match=r"'nav\.nobody' names no known planner"):
        registry.check_sections(load_config(None, ["nav.nobody.x=1"]).nav, cls)
    with pytest.raises(UserError, match=r"unknown config key 'nav\.random_frontier'"):
        load_config(None, ["nav.random_frontier=3"])


def test_plugin_section_from_a_config_file(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    cls = registry.resolve(EXAMPLE)
    path = tmp_path / "run.toml"
    path.write_text("[nav.random_frontier]\nspeed_mps = 0.25\n")
    assert load_config(path).nav.section(cls.name, cls.config_type).speed_mps == 0.25
    path.write_text("[nav.random_frontier]\nspeed = 0.25\n")
    with pytest.raises(UserError, match=r"unknown config key 'nav\.random_frontier\.speed'"):
        load_config(path).nav.section(cls.name, cls.config_type)


def test_entry_point_of_an_installed_distribution(tmp_path, monkeypatch):
    write_distribution(
        tmp_path,
        {"random_frontier": EXAMPLE, "target": "nowhere:Nothing", "misnamed": EXAMPLE},
        {},
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.syspath_prepend(str(ROOT))
    entries = registry.registered()
    assert entries["random_frontier"].source == "entry point of demo-planners 0.1"
    assert entries["target"].builtin  # a built-in's name stays the built-in's
    assert registry.resolve("random_frontier").name == "random_frontier"
    with pytest.raises(UserError, match="the entry point's name must be the planner's name"):
        registry.resolve("misnamed")
    assert registry.describe(entries["random_frontier"])[0] == "nav.random_frontier"


BAD_MODULES = {
    "broken_inside": "import numpy\nimport no_such_dependency_xyz\n",
    "raises_inside": "raise RuntimeError('boom at import')\n",
    "not_a_planner": """
        class Half:
            name = "half"
            def step(self, inp): ...
            def visuals(self): ...
    """,
    "bad_config": """
        class BadConfig:
            name = "bad_config"
            config_type = dict
            def step(self, inp): ...
            def reframe(self, t): ...
            def visuals(self): ...
            def stats(self): return {}
    """,
    "no_attributes": """
        from slam_uav.config import Section
        class NoAttributes:
            name = "no_attributes"
            config_type = Section
            def __init__(self, cfg, altitude_m): ...
            def step(self, inp): ...
            def reframe(self, t): ...
            def visuals(self): ...
            def stats(self): return {}
    """,
    "bad_init": """
        from slam_uav.config import Section
        class BadInit:
            name = "bad_init"
            config_type = Section
            def __init__(self, cfg): ...
            def step(self, inp): ...
            def reframe(self, t): ...
            def visuals(self): ...
            def stats(self): return {}
    """,
}


@pytest.mark.parametrize(
    ("nav", "needle"),
    [
        ("teleport", "unknown nav 'teleport' (known: tour, explore, target, wall"),
        ("no_such_module_xyz:Planner", "no module named 'no_such_module_xyz'"),
        ("examples.random_frontier:Missing", "has no attribute 'Missing'"),
        ("broken_inside:P", "importing 'broken_inside' failed: ModuleNotFoundError"),
        ("raises_inside:P", "importing 'raises_inside' failed: RuntimeError: boom at import"),
        ("not_a_planner:Half", "Half is not a planner: it has no reframe, stats, config_type"),
        ("bad_config:BadConfig", "config_type must be a subclass of slam_uav.config.Section"),
        ("math:pi", "is not a class"),
        ("no_colon_class:", "expected package.module:ClassName"),
    ],
)
def test_bad_plugins_are_user_errors(tmp_path, monkeypatch, nav, needle):
    for name, text in BAD_MODULES.items():
        (tmp_path / f"{name}.py").write_text(textwrap.dedent(text))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(ROOT)
    with pytest.raises(UserError) as err:
        registry.resolve(nav)
    assert needle in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("target", "needle"),
    [
        ("no_attributes:NoAttributes", "it has no stops, done, done_reason"),
        ("bad_init:BadInit", "BadInit(cfg, altitude_m) failed: TypeError"),
    ],
)
def test_bad_planner_instances_are_user_errors(tmp_path, monkeypatch, target, needle):
    for name, text in BAD_MODULES.items():
        (tmp_path / f"{name}.py").write_text(textwrap.dedent(text))
    monkeypatch.syspath_prepend(str(tmp_path))
    cls = registry.resolve(target)
    with pytest.raises(UserError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        registry.build(cls, load_config().nav, 1.0, target)
