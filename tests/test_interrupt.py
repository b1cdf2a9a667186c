"""Ctrl-C during long native calls: the API raises KeyboardInterrupt promptly, the command
prints one line, exits 130 and leaves no file; progress is reported from the native side."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import gridweave
from gridweave import patterns, volume
from gridweave.cli import main
from gridweave.lights import radiosity

#: The promise: a signal is honoured within half a second.
PROMPT = 0.5

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


@contextlib.contextmanager
def _interrupt_after(delay: float) -> Iterator[list[float]]:
    """SIGINT to this process after ``delay`` s unless the block has ended; yields [time sent]."""
    sent: list[float] = []
    ended = threading.Event()
    lock = threading.Lock()

    def fire() -> None:
        if ended.wait(delay):
            return
        with lock:
            if not ended.is_set():
                sent.append(time.monotonic())
                os.kill(os.getpid(), signal.SIGINT)

    t = threading.Thread(target=fire, daemon=True)
    t.start()
    try:
        yield sent
    finally:
        with lock:
            ended.set()
        t.join()


# each call would run for many seconds (far more than the delay) on any CPU
LONG_CALLS = {
    "render": lambda: gridweave.render("siemens-star", spp=256, size=(2048, 2048)),
    "independent": lambda: gridweave.render("siemens-star", "independent", spp=256, size=(2048, 2048)),
    "reference": lambda: gridweave.reference("wheel", (1024, 1024), spp=2048),
    "exact reference": lambda: gridweave.reference("rings", (4096, 4096)),
    "volume": lambda: volume.render_volume(volume.load_volume("mlobb:64"), planes=4096, size=(2048, 2048)),
    "pattern": lambda: patterns.generate("fpo", 1 << 16),
    "lit render": lambda: gridweave.render("soft-shadows", spp=64, pattern="sobol", size=(2048, 2048)),
    "radiosity": lambda: radiosity("cornell", vpls=4096, method="all", filter="none", size=(1024, 1024)),
}


@pytest.mark.parametrize("name", LONG_CALLS)
def test_the_api_raises_keyboard_interrupt_promptly(name: str) -> None:
    call = LONG_CALLS[name]
    with _interrupt_after(0.3) as sent, pytest.raises(KeyboardInterrupt):
        call()
    assert sent, "the call returned before the signal was sent: make it longer"
    assert time.monotonic() - sent[0] < PROMPT


def test_progress_counts_up_to_a_fixed_total() -> None:
    seen: list[tuple[int, int]] = []
    # about 0.7 s on two idle cores of a 2020s CPU: many progress periods (50 ms) on any machine
    gridweave.render("siemens-star", spp=64, size=(2048, 2048), pattern="sobol",
                     progress=lambda d, t: seen.append((d, t)))
    assert len(seen) >= 2, "a render of this size runs longer than two progress periods"
    done = [d for d, _ in seen]
    totals = {t for _, t in seen}
    # units of work (grids or bands of grids) are announced once and counted once each
    assert done == sorted(done)
    assert len(totals) == 1 and totals.pop() > 0
    assert all(d <= t for d, t in seen)


def test_radiosity_counts_its_vpls() -> None:
    seen: list[tuple[int, int]] = []
    # all 1024 VPLs in every pixel: well over two progress periods (50 ms) on any machine
    radiosity("cornell", vpls=1024, method="all", filter="none", size=(256, 256),
              progress=lambda d, t: seen.append((d, t)))
    assert len(seen) >= 2
    done = [d for d, _ in seen]
    assert done == sorted(done)
    assert {t for _, t in seen} == {1024}


def test_a_failing_progress_callback_stops_the_render() -> None:
    def boom(done: int, total: int) -> None:
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        gridweave.render("siemens-star", spp=256, size=(2048, 2048), progress=boom)


def test_the_command_exits_130_with_one_line_and_no_file(tmp_path: Path) -> None:
    out = tmp_path / "star.png"
    code = ("import sys, gridweave.cli as c; print('ready', flush=True); "
            f"sys.exit(c.main(['render', 'siemens-star', '--spp', '256', '--size', '2048x2048', '-o', {str(out)!r}]))")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.3)
    t = time.monotonic()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert time.monotonic() - t < PROMPT + 0.5  # the interpreter's exit included
    assert p.returncode == 130
    assert err.strip().splitlines() == ["gridweave: error: interrupted"]
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_write_keeps_the_existing_output(tmp_path: Path) -> None:
    out = tmp_path / "star.npy"
    np.save(out, np.zeros(3))
    before = out.read_bytes()
    with _interrupt_after(0.3) as sent:
        rc = main(["render", "siemens-star", "--spp", "256", "--size", "2048x2048", "-o", str(out)])
    assert sent and rc == 130
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["star.npy"]
