"""``bench train``: F1-NN training, contributed through the ``racebench_commands`` hook."""

from racebench import hookimpl
from racebench.f1nn.cli import train


@hookimpl
def racebench_commands():
    return [train]
