"""IPOPT's option list, parsed from IPOPT's own documentation, and the check of pass-through values."""

import pytest

from racebench.errors import InputError
from racebench.mintime.ipopt_options import check_ipopt_option, ipopt_options, parse_documentation

DOC = '''
### Termination ###

tol                                    0 <  (      1e-08) <  +inf
   Desired convergence tolerance (relative).

print_level                            0 <= (          5) <= 12
   Output verbosity level.

mu_strategy                   ("monotone")
   Update strategy for barrier parameter.
   Possible values:
    - monotone                [use the monotone (Fiacco-McCormick) strategy]
    - adaptive                [use the adaptive update strategy]

adaptive_mu_restore_previous_iterate("no")
   Possible values:
    - no                      [don't restore accepted iterate]
    - yes                     [restore accepted iterate]

output_file                   ("")
   File name of desired output file.
   Possible values:
    - *                       [Any acceptable standard file name]
'''


def test_the_documentation_format_is_parsed():
    opts = parse_documentation(DOC)
    assert set(opts) == {"tol", "print_level", "mu_strategy", "adaptive_mu_restore_previous_iterate", "output_file"}
    tol, level = opts["tol"], opts["print_level"]
    assert (tol.numeric, tol.low, tol.high, tol.low_open, tol.high_open) == (True, 0.0, float("inf"), True, True)
    assert (level.low, level.high, level.low_open, level.high_open) == (0.0, 12.0, False, False)
    assert opts["mu_strategy"].settings == ("monotone", "adaptive")
    assert opts["adaptive_mu_restore_previous_iterate"].settings == ("no", "yes")
    assert opts["output_file"].settings is None  # any string


def test_the_list_comes_from_the_installed_ipopt_once():
    known = ipopt_options()
    assert len(known) > 200 and known is ipopt_options()
    assert (known["bound_frac"].low, known["bound_frac"].high, known["bound_frac"].low_open) == (0.0, 0.5, True)
    assert known["mu_strategy"].settings == ("monotone", "adaptive") and "sb" in known  # sb: set by racebench


@pytest.mark.parametrize("name, value, words", [
    ("linear_solvr", "mumps", "IPOPT has no option 'linear_solvr' (its options: "),
    ("print_level", 13, "IPOPT's print_level must be in [0, 12]"),
    ("tol", 0, "IPOPT's tol must be in (0, inf)"),
    ("tol", float("nan"), "must be a finite number"),
    ("mu_strategy", "fast", "IPOPT's mu_strategy takes one of monotone, adaptive"),
])
def test_bad_values_are_one_line_naming_the_option(name, value, words):
    with pytest.raises(InputError) as exc:
        check_ipopt_option(name, value, f"mintime.ipopt.{name}")
    assert words in str(exc.value) and f"mintime.ipopt.{name}" in str(exc.value)


def test_good_values_pass_and_a_numeric_text_option_stays_text():
    assert check_ipopt_option("print_level", 12, "w") == 12
    assert check_ipopt_option("mu_strategy", "adaptive", "w") == "adaptive"
    assert check_ipopt_option("output_file", 123, "w") == "123"
