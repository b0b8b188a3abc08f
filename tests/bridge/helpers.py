"""Shared test helpers: a synthetic line, free loopback ports, a publisher in another process."""

from __future__ import annotations

import os
import queue
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from racebench.bridge import LineMessage, LineMeta, SessionConfig

ROOT = Path(__file__).resolve().parents[2]


def circle_message(radius_m: float = 3.0, v_mps: float = 2.0, n: int = 200, label: str = "circle") -> LineMessage:
    """A circular line (counter-clockwise), constant speed, 1 m of room each side."""
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    cols = {
        "s_m": radius_m * phi, "x_m": radius_m * np.cos(phi), "y_m": radius_m * np.sin(phi),
        "psi_rad": np.mod(phi + np.pi / 2 + np.pi, 2 * np.pi) - np.pi, "kappa_radpm": np.full(n, 1 / radius_m),
        "vx_mps": np.full(n, v_mps), "ax_mps2": np.zeros(n), "d_m": np.zeros(n),
        "d_left_m": np.ones(n), "d_right_m": np.ones(n),
    }
    return LineMessage(LineMeta(track=label, vehicle="roboracer", initializer="cl", solver="qss",
                                lap_time_s=2 * np.pi * radius_m / v_mps), cols)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listen_config(port: int) -> SessionConfig:
    return SessionConfig(listen=(f"tcp/127.0.0.1:{port}",), multicast_scouting=False)


def connect_config(port: int) -> SessionConfig:
    return SessionConfig(connect=(f"tcp/127.0.0.1:{port}",), multicast_scouting=False)


def env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT) + os.pathsep + e.get("PYTHONPATH", "")
    return e


class PublisherProcess:
    """``tests/bridge/publisher_proc.py`` in a child process, driven line by line over stdin.

    Every command is answered by one stdout line; ``ask`` waits at most ``timeout_s`` for it.
    Always used as a context manager: the child is told to exit, then killed if it lingers.
    """

    def __init__(self, port: int, key: str, *extra: str):
        self.proc = subprocess.Popen(
            [sys.executable, str(Path(__file__).with_name("publisher_proc.py")), str(port), key, *extra],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(), cwd=ROOT)
        self._lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        assert self._get(30.0) == "ready"

    def _read(self):
        for line in self.proc.stdout:
            self._lines.put(line.strip())

    def _get(self, timeout_s: float) -> str:
        try:
            return self._lines.get(timeout=timeout_s)
        except queue.Empty:
            raise AssertionError(f"publisher process silent for {timeout_s} s; stderr: {self._stderr()}") from None

    def _stderr(self) -> str:
        if self.proc.poll() is None:
            return "(still running)"
        return self.proc.stderr.read()[-2000:]

    def ask(self, command: str, timeout_s: float = 15.0) -> str:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        return self._get(timeout_s)

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.ask("exit", timeout_s=10.0)
            except (AssertionError, BrokenPipeError, OSError):
                pass
            try:
                self.proc.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5.0)
        for stream in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            try:
                stream.close()
            except OSError:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
