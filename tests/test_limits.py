"""racebench.limits: size limits refused up front, in one line naming the limit."""

import os

import pytest

from racebench import limits
from racebench.errors import InputError


def test_a_pipe_or_device_is_refused_without_being_read(tmp_path):
    fifo = tmp_path / "car.toml"
    os.mkfifo(fifo)  # opening it for reading would block until a writer comes
    with pytest.raises(InputError, match="car.toml: not a regular file"):
        limits.read_capped(fifo, 100, "vehicle file", "MAX_VEHICLE_FILE_BYTES")
    with pytest.raises(InputError, match="/dev/zero: not a regular file"):
        limits.read_capped("/dev/zero", 100, "vehicle file", "MAX_VEHICLE_FILE_BYTES")


def test_a_file_beyond_the_cap_is_refused_naming_the_limit(tmp_path):
    big = tmp_path / "big.csv"
    with open(big, "wb") as fh:
        fh.truncate(101)  # sparse: no time spent writing it
    with pytest.raises(InputError, match=r"big.csv: 101 bytes exceed the limit of 100 .*limits.MAX_X"):
        limits.read_capped(big, 100, "track file", "MAX_X")
    big.write_bytes(b"x" * 100)
    assert limits.read_capped(big, 100, "track file", "MAX_X") == b"x" * 100


@pytest.mark.parametrize("name", ["run-1", "monza_2026.v2", "a+b", "x" * limits.MAX_NAME_CHARS])
def test_safe_run_names_pass(name):
    assert limits.check_run_name(name) == name


@pytest.mark.parametrize("name, words", [
    ("x" * 300, "300 characters exceed the limit of 100"),
    ("/" * 3000, "3000 characters exceed"),
    ("../../../escaped", "a run name is one folder name"),
    ("/tmp/abs", "a run name is one folder name"),
    (".", "not starting with '.'"),
    ("..", "not starting with '.'"),
    ("a/b", "one folder name"),
    ("", "one folder name"),
    ("red\x1b[31m", r"'red\\x1b\[31m'"),  # shown escaped, never echoed raw
    ("tab\there", r"'tab\\there'"),
])
def test_unsafe_run_names_are_one_line(name, words):
    with pytest.raises(InputError, match=words) as info:
        limits.check_run_name(name)
    assert "\n" not in str(info.value) and "\x1b" not in str(info.value)


def test_counts_beyond_a_limit_name_it():
    assert limits.check_count(10, 10, "--repeat", "MAX_REPEAT") == 10
    with pytest.raises(InputError, match=r"--repeat: 11 exceeds the limit of 10 \(racebench.limits.MAX_REPEAT\)"):
        limits.check_count(11, 10, "--repeat", "MAX_REPEAT")
