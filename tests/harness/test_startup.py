"""``bench --help`` and ``bench list`` start without the heavy libraries (issue 21, item 3).

Both load every plugin (the help lists plugin commands), so this guards every plugin module and
the package ``__init__``s: registering names, options and commands must not import a solver,
a network or a data-frame library. Run in a fresh interpreter, as a user runs ``bench``, with
this checkout's racebench and its example plugin first on the path.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("torch", "casadi", "cvxpy", "clarabel", "scipy", "pandas", "pyarrow", "distributed", "dask", "zenoh",
         "matplotlib", "rosbags")

PROBE = """
import sys
from racebench.harness.cli import main
try:
    main(sys.argv[1:], prog_name="bench")
except SystemExit as exc:
    code = exc.code
heavy = sorted(m for m in {heavy!r} if m in sys.modules)
print("HEAVY=" + ",".join(heavy))
sys.exit(code)
""".format(heavy=HEAVY)


def run_bench(*args: str) -> subprocess.CompletedProcess:
    paths = [str(ROOT), str(ROOT / "examples" / "racebench-shortest"), os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}
    return subprocess.run([sys.executable, "-c", PROBE, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=60)


@pytest.mark.parametrize("args", [("--help",), ("list",)])
def test_bench_starts_without_heavy_libraries(args):
    proc = run_bench(*args)
    assert proc.returncode == 0, proc.stderr
    assert "failed to load" not in proc.stdout  # every plugin registered, none skipped
    if args == ("list",):
        assert "shortest" in proc.stdout and "mintime" in proc.stdout and "calibrate" in proc.stdout
    else:
        assert "train" in proc.stdout and "stream" in proc.stdout  # plugin commands are listed
    assert proc.stdout.strip().splitlines()[-1] == "HEAVY="
