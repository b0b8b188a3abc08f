from tests.mintime.helpers import f1, roboracer, tum_racecar, tum_track  # noqa: F401  (fixtures)
