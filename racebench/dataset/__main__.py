"""``python -m racebench.dataset``: the ``bench dataset`` commands without the main CLI."""

from racebench.dataset.cli import dataset

dataset()
