"""Built-in telemetry sources for the expert-raceline dataset (see racebench.dataset.sources)."""
