"""The TUM database library: fetching it from an archive into the cache."""

import zipfile

import pytest

from racebench.errors import InputError
from racebench.tumdb import fetch_database, load_track, track_names


def test_fetch_from_local_archive_into_cache(tum_archive, tmp_path, no_data):
    archive = tum_archive(tmp_path / "master.zip")  # made from the shared data; then only the cache remains
    folder = fetch_database(str(archive))
    assert sorted(p.name for p in (folder / "tracks").iterdir()) == ["Monza.csv", "Spa.csv"]
    assert (folder / "LICENSE").is_file() and not (folder / "README.md").exists()
    assert track_names() == ["Monza", "Spa"]
    assert "tum-raceline" in load_track("Spa", 2.0).lines


def test_fetch_rejects_a_wrong_archive(tmp_path):
    bad = tmp_path / "bad.zip"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("x/readme.txt", "hi")
    with pytest.raises(InputError, match="no tracks/"):
        fetch_database(str(bad))
    (tmp_path / "notzip.zip").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="cannot fetch"):
        fetch_database(str(tmp_path / "notzip.zip"))
