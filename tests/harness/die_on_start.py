"""A dask worker preload (``distributed.worker.preload``) that kills its worker process while it starts.

:data:`DIE_ENV` = ``always``: every worker dies (a cluster that cannot start); a file path: the
first worker starts and leaves the file, every later one (a nanny's restart) dies, as a restarted
worker killed by its nanny under load does.
"""

import os
from pathlib import Path

DIE_ENV = "RACEBENCH_TEST_DIE_ON_START"
PRELOAD = "tests.harness.die_on_start"

_how = os.environ.get(DIE_ENV, "")
if _how == "always" or (_how and Path(_how).exists()):
    os._exit(9)
if _how:
    Path(_how).write_text(str(os.getpid()))
