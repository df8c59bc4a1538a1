"""The packaged defaults equal the documented copy, and bad configs say file, key, problem."""

from __future__ import annotations

from pathlib import Path

import pytest

from gripwatch.config import default_toml_text, load_config
from gripwatch.errors import ConfigError

REPO = Path(__file__).resolve().parents[1]


def test_packaged_defaults_equal_documented_copy() -> None:
    assert default_toml_text() == (REPO / "configs" / "default.toml").read_text(encoding="utf-8")


def test_defaults_load_and_match_the_file() -> None:
    cfg = load_config()
    assert cfg.planner.mu == 0.5
    assert cfg.planner.rank_by == "friction"
    assert cfg.part.up_axis == "z"
    assert ".stl" in cfg.watch.extensions


def test_user_file_overrides_one_key(tmp_path: Path) -> None:
    f = tmp_path / "c.toml"
    f.write_text("[planner]\nmu = 0.25\n")
    cfg = load_config(f)
    assert cfg.planner.mu == 0.25
    assert cfg.planner.epsilon == load_config().planner.epsilon


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[planner]\nmu = -1\n", r"c\.toml: planner\.mu: must be >= 0"),
        ("[planner]\nmuu = 1\n", r"c\.toml: planner\.muu: unknown setting"),
        ("[nope]\n", r"c\.toml: nope: unknown section$"),
        ("mu = 0.3\n", r"c\.toml: mu: unknown section; a key 'mu' belongs under \[planner\]$"),
        ("[planner]\nmu = 'high'\n", r"c\.toml: planner\.mu: expected a number"),
        (
            "[planner]\nmin_opening = 9\nmax_opening = 5\n",
            r"c\.toml: planner\.min_opening: 9: must not exceed max_opening = 5 "
            r"\(from .*c\.toml\)$",
        ),
        (
            "[planner]\nmin_opening = 200\n",
            r"planner\.min_opening: 200: must not exceed max_opening = 150 "
            r"\(from <packaged default\.toml>\)$",
        ),
        ("[planner\n", r"c\.toml: not valid TOML"),
        ("[compute]\nthreads = -1\n", r"c\.toml: compute\.threads: must be >= 0"),
        ("[compute]\nthreads = 1.5\n", r"c\.toml: compute\.threads: expected a whole number"),
        (
            "[part.com_override]\n'a.stl' = [1, 2]\n",
            r"part\.com_override\.a\.stl: expected \[x, y, z\]",
        ),
    ],
)
def test_bad_config_names_file_key_and_problem(tmp_path: Path, text: str, match: str) -> None:
    f = tmp_path / "c.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_config(f)


def test_missing_config_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="file not found"):
        load_config(tmp_path / "missing.toml")



def test_the_thread_count_is_automatic_unless_given(tmp_path: Path) -> None:
    assert load_config().compute.threads == 0
    assert load_config().compute.plan_threads is None  # the planner's automatic count
    f = tmp_path / "c.toml"
    f.write_text("[compute]\nthreads = 3\n")
    assert load_config(f).compute.plan_threads == 3


def test_the_environment_names_a_config_and_its_errors_say_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    good = tmp_path / "good.toml"
    good.write_text("[planner]\nmu = 0.3\n", encoding="utf-8")
    monkeypatch.setenv("GRIPWATCH_CONFIG", str(good))
    assert load_config().planner.mu == 0.3
    assert load_config().source == f"{good} (from $GRIPWATCH_CONFIG)"
    bad = tmp_path / "bad.toml"
    bad.write_text("[planner]\nmu = -1\n", encoding="utf-8")
    monkeypatch.setenv("GRIPWATCH_CONFIG", str(bad))
    with pytest.raises(ConfigError) as info:
        load_config()
    assert str(info.value) == f"{bad} (from $GRIPWATCH_CONFIG): planner.mu: must be >= 0"
    monkeypatch.setenv("GRIPWATCH_CONFIG", str(tmp_path / "gone.toml"))
    with pytest.raises(ConfigError) as info:
        load_config()
    assert str(info.value) == f"{tmp_path / 'gone.toml'} (from $GRIPWATCH_CONFIG): file not found"
    # a --config file wins over the environment and is named as given
    assert load_config(good).source == str(good)


def test_a_config_that_is_not_utf8_is_named_not_a_traceback(tmp_path: Path) -> None:
    u16 = tmp_path / "u16.toml"
    u16.write_text("[planner]\nmu = 0.3\n", encoding="utf-16")  # as a Windows editor saves
    with pytest.raises(ConfigError) as info:
        load_config(u16)
    assert str(info.value) == f"{u16}: not UTF-8 text: it is UTF-16; save it as UTF-8"
    u32 = tmp_path / "u32.toml"
    u32.write_text("[planner]\nmu = 0.3\n", encoding="utf-32")  # was called UTF-16
    with pytest.raises(ConfigError) as info:
        load_config(u32)
    assert str(info.value) == f"{u32}: not UTF-8 text: it is UTF-32; save it as UTF-8"
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes("[planner]\nmu = 0.3 # café\n".encode("latin-1"))  # é is byte 0xe9
    with pytest.raises(ConfigError) as info:
        load_config(latin1)
    assert str(info.value) == (
        f"{latin1}: not UTF-8 text: byte 0xe9 at offset 24; save it as UTF-8"
    )


def test_a_utf8_config_with_a_byte_order_mark_loads(tmp_path: Path) -> None:
    # Notepad's "UTF-8" starts with a BOM, which TOML refused at line 1, column 1
    marked = tmp_path / "bom.toml"
    marked.write_bytes("[planner]\nmu = 0.3 # café\n".encode("utf-8-sig"))
    assert load_config(marked).planner.mu == 0.3


@pytest.mark.parametrize(
    "argv",
    [["plan", "part.stl"], ["check", "part.stl"], ["history"], ["replay"], ["demo"],
     ["watch", "."]],
)
def test_every_command_says_a_config_is_not_utf8_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str]
) -> None:
    from gripwatch.cli import main

    u16 = tmp_path / "u16.toml"
    u16.write_text("[planner]\nmu = 0.3\n", encoding="utf-16")
    assert main([*argv, "--config", str(u16)]) == 2
    err = capsys.readouterr().err
    assert err == f"gripwatch: {u16}: not UTF-8 text: it is UTF-16; save it as UTF-8\n"


_UNITS_KNOWN = (
    "use mm, cm, m, in or angstrom, nanometer, micron, millimeter, centimeter, decimeter,"
    " meter, decameter, hectometer, kilometer, microinch, mil, inch, foot, yard, mile"
    " (plurals too)"
)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        # every file then failed as "over the 0 MB limit"
        ("[part]\nmax_file_mb = 0\n", "part.max_file_mb: must be > 0"),
        ("[part]\nmax_file_mb = -5\n", "part.max_file_mb: must be > 0"),
        # the watcher died of an OverflowError sizing its limit
        ("[part]\nmax_file_mb = inf\n", "part.max_file_mb: must be a finite number"),
        # these named "part settings" instead of the file, and only once a part was read
        ("[part]\ndensity = -1.0\n", "part.density: must be >= 0"),
        ("[part]\ndensity = inf\n", "part.density: must be a finite number"),
        ("[part]\nsimplify_tolerance = -0.1\n", "part.simplify_tolerance: must be >= 0"),
        ("[part]\nup_axis = 'w'\n", 'part.up_axis: must be "x", "y" or "z"'),
        # STL lengths were labelled furlong; a 3MF part failed at load
        ("[part]\nunits = 'furlong'\n", f"part.units: unknown unit 'furlong'; {_UNITS_KNOWN}"),
        ("[part]\nunits = ''\n", f"part.units: unknown unit ''; {_UNITS_KNOWN}"),
    ],
)
def test_part_settings_are_refused_at_load_naming_the_file(
    tmp_path: Path, text: str, message: str
) -> None:
    _refused_naming_the_file(tmp_path, text, message)


def _refused_naming_the_file(tmp_path: Path, text: str, message: str) -> None:
    f = tmp_path / "c.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(f)
    assert str(info.value) == f"{f}: {message}"


def test_part_units_are_the_ones_the_loader_converts(tmp_path: Path) -> None:
    import trimesh

    from gripwatch.config import PART_UNITS
    from gripwatch.parts.frames import PLANE_AXES

    factors = {u: trimesh.units.unit_conversion(u, "mm") for u in PART_UNITS}
    assert (factors["in"], factors["inches"], factors["feet"]) == (25.4, 25.4, 304.8)
    assert factors["m"] == pytest.approx(1000.0) and factors["micron"] == pytest.approx(1e-3)
    assert sorted(PLANE_AXES) == ["x", "y", "z"]  # the up axes PartSettings accepts
    f = tmp_path / "c.toml"
    f.write_text("[part]\nunits = 'Inches'\n", encoding="utf-8")  # as trimesh: any case
    assert load_config(f).part.units == "Inches"


def test_every_part_unit_gives_a_torque_in_newton_metres() -> None:
    """part.units took foot, yard, mil and others the planner's torque table did not
    know: a part with a density then failed with 'parameter units = ...'. The table's
    metres agree with trimesh's conversions, an independent table."""
    import trimesh
    from shapely.geometry import box

    import planner
    from gripwatch.config import PART_UNITS
    from planner.units import metres_per_unit

    for unit in sorted(PART_UNITS) + [" Feet ", "MM"]:
        want = trimesh.units.unit_conversion(unit.strip().lower(), "m")
        assert metres_per_unit(unit) == pytest.approx(want, rel=1e-12), unit
    # a 4 x 2 plate with its com given outside it: torque = 1 kg * g * delta in metres
    params = planner.PlanParams(epsilon=0.1)
    res = planner.plan(box(0, 0, 4, 2), params=params, com=(10.0, 1.0), units="foot",
                       mass_kg=1.0).to_json()
    worst = max(res["grips"], key=lambda g: g["delta"])
    assert worst["delta"] > 0.1
    assert worst["torque"] == pytest.approx(9.80665 * 0.3048 * worst["delta"], rel=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        # plan's table then left out its last two grips and the SVG writer refused it
        ("[rerun]\ntop_n = -1\n", "rerun.top_n: must be >= 0"),
        # these failed only when an archive opened, naming its file, not the setting
        ("[archive]\nchunk_kb = -1\n", "archive.chunk_kb: must be >= 1"),
        ("[archive]\nchunk_kb = 0\n", "archive.chunk_kb: must be >= 1"),
        ("[archive]\ncompression = 'gz'\n", 'archive.compression: must be "zstd", "lz4" or "none"'),
        ("[archive]\nrotate_mb = 0\n", "archive.rotate_mb: must be > 0"),
        ("[archive]\nrotate_mb = -1.5\n", "archive.rotate_mb: must be > 0"),
        # an OverflowError traceback when the archive opened
        ("[archive]\nrotate_mb = inf\n", "archive.rotate_mb: must be a finite number"),
        # the polling observer's thread died of an OverflowError
        ("[watch]\npoll_interval_s = inf\n", "watch.poll_interval_s: must be a finite number"),
        # no part would ever be planned
        ("[watch]\ndebounce_s = inf\n", "watch.debounce_s: must be a finite number"),
        ("[watch]\nstable_s = inf\n", "watch.stable_s: must be a finite number"),
        ("[watch]\nread_retries = -1\n", "watch.read_retries: must be >= 0"),
        # a huge finite time broke the waits as inf did: the polling thread died
        ("[watch]\npoll_interval_s = 1e300\n",
         "watch.poll_interval_s: must be at most 86400 s (a day)"),
        ("[watch]\nstable_s = 86400.5\n", "watch.stable_s: must be at most 86400 s (a day)"),
        ("[watch]\npart_timeout_s = 1e300\n",
         "watch.part_timeout_s: must be at most 86400 s (a day), or inf for no limit"),
    ],
)
def test_rerun_archive_and_watch_settings_are_refused_at_load(
    tmp_path: Path, text: str, message: str
) -> None:
    _refused_naming_the_file(tmp_path, text, message)


def test_limits_that_mean_no_limit_and_zero_grips_drawn_are_accepted(tmp_path: Path) -> None:
    f = tmp_path / "c.toml"
    f.write_text(
        "[rerun]\ntop_n = 0\n[archive]\nchunk_kb = 1\n"
        "[watch]\npart_timeout_s = inf\nshutdown_grace_s = inf\n",
        encoding="utf-8",
    )
    cfg = load_config(f)
    assert (cfg.rerun.top_n, cfg.archive.chunk_kb) == (0, 1)
    assert cfg.watch.part_timeout_s == cfg.watch.shutdown_grace_s == float("inf")


def test_archive_compressions_are_the_writers() -> None:
    from gripwatch.archive.writer import COMPRESSIONS
    from gripwatch.config import ARCHIVE_COMPRESSIONS

    assert ARCHIVE_COMPRESSIONS == tuple(COMPRESSIONS) == ("zstd", "lz4", "none")


def test_a_users_ignore_list_replaces_the_default_one(tmp_path: Path) -> None:
    # as docs/watch.md and the default.toml comment say: nothing is merged
    f = tmp_path / "c.toml"
    f.write_text('[watch]\nignore = ["skip*"]\n', encoding="utf-8")
    assert ".*" in load_config().watch.ignore
    assert load_config(f).watch.ignore == ("skip*",)
    assert "a list you give replaces the default list" in default_toml_text()
