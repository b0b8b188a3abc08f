"""Tests of the example plugin packages under examples/."""
