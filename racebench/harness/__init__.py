"""The harness: plugin discovery, the runner, results, statistics and the command line."""
