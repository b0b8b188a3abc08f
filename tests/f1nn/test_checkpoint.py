import shutil

import pytest
import torch

from racebench.errors import InputError
from racebench.f1nn.api import predict_line
from racebench.f1nn.checkpoint import load_checkpoint
from racebench.f1nn.select import choose

from .helpers import wavy_track


def _one_line(exc) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


@pytest.mark.slow
def test_corrupt_file_is_one_line_naming_it(tmp_path, tiny_checkpoints):
    bad = tmp_path / "broken.pt"
    bad.write_bytes((tiny_checkpoints / "study-all.pt").read_bytes()[:500])
    with pytest.raises(InputError) as exc:
        load_checkpoint(bad)
    assert str(bad) in _one_line(exc)
    junk = tmp_path / "junk.pt"
    junk.write_text("not a checkpoint")
    with pytest.raises(InputError) as exc:
        load_checkpoint(junk)
    assert str(junk) in _one_line(exc)


@pytest.mark.slow
@pytest.mark.parametrize("change", ["windows", "variant", "scales", "weights", "missing", "format"])
def test_mismatched_metadata_is_one_line_naming_the_file(tmp_path, tiny_checkpoints, change):
    blob = torch.load(tiny_checkpoints / "study-all.pt", weights_only=True)
    meta = blob["meta"]
    if change == "windows":
        meta["windows"] = {**meta["windows"], "history": meta["windows"]["history"] + 1}
    elif change == "variant":
        meta["variant"] = "residual"
    elif change == "scales":
        meta["scales"] = {**meta["scales"], "length_scale_m": 1.0}
    elif change == "weights":
        blob["state_dict"]["head.0.weight"] = blob["state_dict"]["head.0.weight"][:, :3]
    elif change == "missing":
        del meta["dataset_hash"]
    else:
        blob["format"] = "something-else"
    path = tmp_path / f"{change}.pt"
    torch.save(blob, path)
    with pytest.raises(InputError) as exc:
        load_checkpoint(path)
    assert str(path) in _one_line(exc)


@pytest.mark.slow
def test_variant_asked_must_match(tiny_checkpoints):
    with pytest.raises(InputError, match="study-all.pt"):
        load_checkpoint(tiny_checkpoints / "study-all.pt", "residual")


@pytest.mark.slow
def test_held_out_rule_cannot_be_bypassed(tiny_checkpoints, tiny_tracks):
    gamma = tiny_tracks["Gamma"].track  # named tum:Gamma; 'all' trained on it, fold 0 held it out
    auto = choose(gamma, "study", directory=tiny_checkpoints)
    assert auto.fold == "0" and "Gamma" in auto.meta["held_out"]
    with pytest.raises(InputError) as exc:
        choose(gamma, "study", str(tiny_checkpoints / "study-all.pt"))
    msg = _one_line(exc)
    assert "study-all.pt" in msg and "trained on Gamma" in msg
    # the same geometry under another name is recognized by its fingerprint
    renamed = wavy_track("my-copy", lobes=5, amp=0.15, radius_m=180.0)
    with pytest.raises(InputError, match="trained on Gamma"):
        choose(renamed, "study", str(tiny_checkpoints / "study-all.pt"))
    # a fold checkpoint that trained on Alpha refuses Alpha too
    with pytest.raises(InputError, match="trained on Alpha"):
        predict_line(tiny_tracks["Alpha"].track, 2.5, "study", str(tiny_checkpoints / "study-fold0.pt"))


@pytest.mark.slow
def test_missing_fold_is_a_clear_error(tmp_path, tiny_checkpoints, tiny_tracks):
    shutil.copy(tiny_checkpoints / "study-all.pt", tmp_path / "study-all.pt")
    with pytest.raises(InputError, match="no 'study' fold checkpoint holds out Gamma"):
        choose(tiny_tracks["Gamma"].track, "study", directory=tmp_path)
