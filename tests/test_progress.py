"""Long commands draw progress on a terminal (on stderr, so stdout stays machine-readable),
and draw nothing with --quiet or when stderr is piped."""

from __future__ import annotations

import json
import os
import pty
import subprocess
import sys

import pytest


def _run_with_tty_stderr(args: list[str]) -> tuple[int, str, bytes]:
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="100", TERM="xterm")
    r = subprocess.run([sys.executable, "-m", "gridweave.cli", *args], stdout=subprocess.PIPE, stderr=slave,
                       env=env, timeout=300)
    os.close(slave)
    err = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # the pty is closed once the child is gone
            break
        if not chunk:
            break
        err += chunk
    os.close(master)
    return r.returncode, r.stdout.decode(), err


@pytest.mark.parametrize("argv,label", [
    (["report", "--figures", "3", "--json"], b"figures"),
    (["pattern", "random", "-n", "64", "--sets", "4"], b"random sets"),
])
def test_progress_on_a_terminal_and_not_with_quiet(tmp_path, argv, label):
    out = ["--out", str(tmp_path / "r")] if argv[0] == "report" else ["-o", str(tmp_path / "p.txt")]
    rc, stdout, err = _run_with_tty_stderr(argv + out)
    assert rc == 0
    assert label in err  # the bar, on the terminal
    if "--json" in argv:
        assert json.loads(stdout)["failed"] == []  # stdout holds only the JSON
    rc, stdout, err = _run_with_tty_stderr(argv + out + ["--quiet"])
    assert rc == 0 and label not in err


def test_quiet_when_piped(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gridweave.cli", "pattern", "random", "-n", "64", "--sets", "4",
                        "-o", str(tmp_path / "p.txt")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stderr == "" and r.stdout == ""
