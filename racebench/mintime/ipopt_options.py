"""IPOPT's own option list, for checking ``-o mintime.ipopt.<name>=<value>`` before the first run.

IPOPT documents every option it registers (name, numeric bounds and default, or the accepted
strings) when asked with ``print_options_documentation``; :func:`ipopt_options` runs a
one-variable problem through CasADi with that option, reads what IPOPT writes to its output file
and parses it, once per process (~20 ms). :func:`check_ipopt_option`
then refuses, in one line naming the option, an unknown name (with the closest known one), a
string outside the accepted ones, a number outside IPOPT's bounds, and inf or NaN (a pass-through
number is a setting, never "no limit": IPOPT writes that as 1e19 or more, see nlp_upper_bound_inf).
"""

from __future__ import annotations

import contextlib
import difflib
import functools
import io
import math
import os
import re
import tempfile
from dataclasses import dataclass

from racebench.errors import InputError

_NUMERIC = re.compile(r"^([a-z][a-z0-9_]*)\s+(-inf|\S+)\s+(<=?)\s+\(\s*(\S+)\)\s+(<=?)\s+(\+inf|\S+)\s*$")
_STRING = re.compile(r'^([a-z][a-z0-9_]*)\s*\("(.*)"\)\s*$')
_SETTING = re.compile(r"^\s+- (\S+)\s")
HIDDEN = ("sb",)
"""Options IPOPT accepts but does not document (``sb``: suppress the banner)."""


@dataclass(frozen=True)
class IpoptOption:
    """One IPOPT option: numeric with bounds (``low``/``high``, strict where ``*_open``) or a string
    with its accepted ``settings`` (``None``: any string, such as a file name)."""

    name: str
    numeric: bool
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    settings: tuple[str, ...] | None = None


def parse_documentation(text: str) -> dict[str, IpoptOption]:
    """The options of IPOPT's ``print_options_documentation`` text, by name."""
    out: dict[str, IpoptOption] = {}
    current: str | None = None
    settings: list[str] = []

    def close() -> None:
        if current is not None and not out[current].numeric:
            any_text = not settings or "*" in settings
            out[current] = IpoptOption(current, False, settings=None if any_text else tuple(settings))

    for line in text.splitlines():
        num, txt = _NUMERIC.match(line), _STRING.match(line)
        if num or txt:
            close()
            current, settings = (num or txt).group(1), []
            if num:
                low, low_op, _, high_op, high = num.group(2, 3, 4, 5, 6)
                out[current] = IpoptOption(current, True, float(low), float(high), low_op == "<", high_op == "<")
            else:
                out[current] = IpoptOption(current, False)
            continue
        setting = _SETTING.match(line)
        if current is not None and setting:
            settings.append(setting.group(1))
    close()
    return out


@functools.cache
def ipopt_options() -> dict[str, IpoptOption]:
    """Every option of the IPOPT that CasADi loads, from IPOPT's own documentation (cached); empty
    if IPOPT wrote none (then nothing is checked here and IPOPT itself refuses a bad option).

    IPOPT writes the documentation to its ``output_file`` (the console stays quiet at
    ``print_level`` 0), so nothing has to be captured from the C stdout.
    """
    import casadi as ca

    x = ca.SX.sym("x")
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "ipopt-options.txt")
        ipopt = {"print_options_documentation": "yes", "print_advanced_options": "yes", "sb": "yes",
                 "max_iter": 0, "print_level": 0, "output_file": path, "file_print_level": 5}
        solver = ca.nlpsol("options", "ipopt", {"x": x, "f": x ** 2}, {"ipopt": ipopt, "print_time": False})
        with contextlib.redirect_stdout(io.StringIO()):  # CasADi's own lines of the 0-iteration solve
            solver(x0=1.0)
        try:
            text = open(path, encoding="utf-8", errors="replace").read()
        except OSError:
            return {}
    options = parse_documentation(text)
    return {**options, **{h: IpoptOption(h, False) for h in HIDDEN}} if options else {}


def check_ipopt_option(name: str, value, where: str):
    """``value`` if IPOPT has option ``name`` and accepts it; one-line InputError naming ``where``."""
    known = ipopt_options()
    opt = known.get(name)
    if not known:
        return value
    if opt is None:
        close = difflib.get_close_matches(name, list(known), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise InputError(f"option {where}: IPOPT has no option '{name}' (its options: "
                         f"https://coin-or.github.io/Ipopt/OPTIONS.html){hint}")
    if opt.numeric:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"option {where}={value!r}: IPOPT's {name} is a number")
        if not math.isfinite(value):
            raise InputError(f"option {where}={value!r}: must be a finite number")
        if value < opt.low or (opt.low_open and value == opt.low) or value > opt.high or (
                opt.high_open and value == opt.high):
            raise InputError(f"option {where}={value!r}: IPOPT's {name} must be in {_interval(opt)}")
        return value
    text = str(value)
    if opt.settings is not None and text not in opt.settings:
        raise InputError(f"option {where}={text!r}: IPOPT's {name} takes one of {', '.join(opt.settings)}")
    return text


def _interval(opt: IpoptOption) -> str:
    low, high = f"{opt.low:g}", f"{opt.high:g}"
    return f"{'(' if opt.low_open else '['}{low}, {high}{')' if opt.high_open else ']'}"
