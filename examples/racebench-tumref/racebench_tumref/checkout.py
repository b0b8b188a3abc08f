"""Where the user's own checkouts are: the reference and trajectory-planning-helpers.

Nothing of the reference is copied into racebench: the plugin runs the checkout a user points it
to, with ``-o tumref.path=DIR`` or ``$RACEBENCH_TUMREF_DIR`` (TUMFTM/global_racetrajectory_optimization)
and ``-o tumref.tph_path=DIR`` or ``$RACEBENCH_TPH_DIR`` (TUMFTM/trajectory_planning_helpers; not
needed where that package is installed). Each is checked for the files the plugin uses, and a
missing or wrong one is one InputError naming the option or the variable.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from racebench.errors import InputError

REF_ENV, TPH_ENV = "RACEBENCH_TUMREF_DIR", "RACEBENCH_TPH_DIR"
REF_FILES = ("opt_mintime_traj/src/opt_mintime.py", "helper_funcs_glob/src/prep_track.py", "params/racecar.ini")
TPH_FILES = ("trajectory_planning_helpers/__init__.py",)


@dataclass(frozen=True)
class Checkouts:
    reference: Path
    tph: Path | None
    """None: trajectory_planning_helpers is imported from wherever Python finds it."""

    @property
    def ini(self) -> Path:
        return self.reference / "params" / "racecar.ini"


def _checked(text: str, where: str, files: tuple[str, ...], what: str) -> Path:
    path = Path(text).expanduser()
    missing = [f for f in files if not (path / f).is_file()]
    if missing:
        found = "does not exist" if not path.is_dir() else f"has no {missing[0]}"
        raise InputError(f"tumref: {where}={text!r} {found}: it must name a checkout of {what}")
    return path.resolve()


def locate(options: dict, environ=os.environ) -> Checkouts:
    """The checkouts from the options, else from the environment; InputError if there is none."""
    if options.get("path"):
        ref = _checked(options["path"], "option tumref.path", REF_FILES, "TUMFTM/global_racetrajectory_optimization")
    elif environ.get(REF_ENV):
        ref = _checked(environ[REF_ENV], f"${REF_ENV}", REF_FILES, "TUMFTM/global_racetrajectory_optimization")
    else:
        raise InputError(f"tumref: no reference checkout: set ${REF_ENV} or -o tumref.path=DIR "
                         "(a checkout of TUMFTM/global_racetrajectory_optimization)")
    tph = None
    if options.get("tph_path"):
        tph = _checked(options["tph_path"], "option tumref.tph_path", TPH_FILES, "TUMFTM/trajectory_planning_helpers")
    elif environ.get(TPH_ENV):
        tph = _checked(environ[TPH_ENV], f"${TPH_ENV}", TPH_FILES, "TUMFTM/trajectory_planning_helpers")
    return Checkouts(ref, tph)


def check_environment(environ=os.environ) -> None:
    """A set but wrong $RACEBENCH_TUMREF_DIR / $RACEBENCH_TPH_DIR is an InputError (unset is fine:
    the option may name the checkout)."""
    for var, files, what in ((REF_ENV, REF_FILES, "TUMFTM/global_racetrajectory_optimization"),
                             (TPH_ENV, TPH_FILES, "TUMFTM/trajectory_planning_helpers")):
        if environ.get(var):
            _checked(environ[var], f"${var}", files, what)
