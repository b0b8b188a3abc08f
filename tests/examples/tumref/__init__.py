"""Tests of examples/racebench-tumref (the reference itself only where $RACEBENCH_TUMREF_DIR names a checkout)."""
