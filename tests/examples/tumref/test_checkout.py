"""Finding the user's checkouts: one error line naming the option or the variable."""

import pytest

from racebench.errors import InputError
from racebench_tumref.checkout import REF_FILES, TPH_FILES, check_environment, locate


def fake_checkout(root, files):
    for f in files:
        (root / f).parent.mkdir(parents=True, exist_ok=True)
        (root / f).write_text("")
    return root


def test_no_checkout_names_the_variable_and_the_option():
    with pytest.raises(InputError, match=r"set \$RACEBENCH_TUMREF_DIR or -o tumref.path=DIR"):
        locate({"path": ""}, environ={})


def test_a_wrong_folder_names_where_it_came_from(tmp_path):
    with pytest.raises(InputError, match=r"\$RACEBENCH_TUMREF_DIR='.*' has no opt_mintime_traj/src/opt_mintime.py"):
        locate({}, environ={"RACEBENCH_TUMREF_DIR": str(tmp_path)})
    with pytest.raises(InputError, match=r"option tumref.path='.*nowhere' does not exist"):
        locate({"path": str(tmp_path / "nowhere")}, environ={})
    with pytest.raises(InputError, match=r"\$RACEBENCH_TPH_DIR='.*' has no trajectory_planning_helpers/__init__.py"):
        check_environment({"RACEBENCH_TPH_DIR": str(tmp_path)})


def test_the_option_wins_over_the_environment(tmp_path):
    ref = fake_checkout(tmp_path / "ref", REF_FILES)
    tph = fake_checkout(tmp_path / "tph", TPH_FILES)
    found = locate({"path": str(ref)}, environ={"RACEBENCH_TUMREF_DIR": str(tmp_path / "other"), "RACEBENCH_TPH_DIR": str(tph)})
    assert (found.reference, found.tph, found.ini) == (ref, tph, ref / "params" / "racecar.ini")
    assert locate({}, environ={"RACEBENCH_TUMREF_DIR": str(ref)}).tph is None  # the installed package then
