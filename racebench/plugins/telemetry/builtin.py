"""Registers the built-in telemetry sources: ``f1-race``, ``tracinginsights``, ``fastf1``, ``csv``."""

from racebench import hookimpl
from racebench.plugins.telemetry.csvlaps import CsvLaps
from racebench.plugins.telemetry.f1race import F1RaceLaps
from racebench.plugins.telemetry.fastf1source import FastF1Laps
from racebench.plugins.telemetry.tracinginsights import TracingInsightsLaps


@hookimpl
def racebench_telemetry_sources():
    return [F1RaceLaps(), TracingInsightsLaps(), FastF1Laps(), CsvLaps()]
