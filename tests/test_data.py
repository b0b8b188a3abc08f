"""Where the data is found: $RACEBENCH_DATA, then the user cache, then ../shared/data beside the
checkout; and the one line a user sees when a track namespace has no data."""

import os
from pathlib import Path

import pytest
from click.testing import CliRunner

import racebench.data as data
from racebench.harness.cli import main
from racebench.tumdb import DB_RELATIVE

REPO = Path(__file__).resolve().parents[1]
FIX = "run 'bench tracks fetch tum'"


def _db(root: Path) -> Path:
    (root / DB_RELATIVE / "tracks").mkdir(parents=True)
    return root / DB_RELATIVE


def test_the_folder_beside_the_checkout_is_found_with_no_variable_set(monkeypatch):
    monkeypatch.delenv("RACEBENCH_DATA", raising=False)
    assert data.BESIDE_CHECKOUT == REPO.parent / "shared" / "data"
    assert data.data_dirs() == [data.cache_dir(), REPO.parent / "shared" / "data"]
    assert data.find_data(DB_RELATIVE) == REPO.parent / "shared" / "data" / DB_RELATIVE
    assert data.root_of(DB_RELATIVE) == REPO.parent / "shared" / "data"


def test_lookup_order_env_then_cache_then_checkout(monkeypatch, tmp_path):
    env, cache = tmp_path / "env", tmp_path / "cache"
    monkeypatch.setenv("RACEBENCH_CACHE", str(cache))
    monkeypatch.setenv("RACEBENCH_DATA", str(env))
    assert data.data_dirs()[:2] == [env, cache]
    assert data.root_of(DB_RELATIVE) == data.BESIDE_CHECKOUT  # neither holds it yet
    _db(cache)
    assert data.root_of(DB_RELATIVE) == cache
    _db(env)
    assert data.root_of(DB_RELATIVE) == env


def _bench(*args):
    return CliRunner().invoke(main, list(args))


def test_list_says_in_one_line_how_to_get_the_tum_tracks(no_data):
    res = _bench("list", "tracks")
    assert res.exit_code == 0
    lines = [ln for ln in res.output.splitlines() if FIX in ln]
    assert len(lines) == 1 and lines[0].startswith("notice: tum: the TUM racetrack database is not installed")
    assert "tum:<name>" in res.output and "builtin:hairpin" in res.output


def test_track_all_runs_what_is_there_and_names_what_is_not(no_data, tmp_path):
    res = _bench("run", "--init", "cl", "--track", "all", "--out", str(tmp_path), "--name", "r")
    assert res.exit_code == 0, res.output
    notice = [ln for ln in res.output.splitlines() if "--track all leaves out tum" in ln]
    assert len(notice) == 1 and FIX in notice[0]
    assert "5 runs" in res.output  # the builtin tracks


def test_a_tum_track_without_the_database_is_one_line_with_the_fix(no_data, tmp_path):
    for spec in ("tum:Spielberg", "Spielberg"):
        res = _bench("run", "--track", spec, "--out", str(tmp_path))
        assert res.exit_code == 2
        assert res.output.count("\n") == 1 and res.output.startswith("error:") and FIX in res.output


@pytest.fixture(scope="module")
def module_scoped_load():
    """What a module-scoped fixture sees: it runs before any function-scoped fixture."""
    from racebench.tumdb import load_track

    return os.environ.get("RACEBENCH_CACHE"), load_track("Monza", 8.0)


def test_module_scoped_fixtures_find_the_data_and_a_test_cache(module_scoped_load, tmp_path_factory):
    cache, track = module_scoped_load
    assert track.name == "tum:Monza" and track.length_m > 5000
    assert Path(cache).is_relative_to(tmp_path_factory.getbasetemp())  # never the user's own cache
