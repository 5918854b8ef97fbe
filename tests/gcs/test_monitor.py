"""`sectorpilot monitor` in a real pseudo-terminal (python's pty module: no tmux needed)."""

from __future__ import annotations

import fcntl
import os
import pty
import re
import select
import signal
import struct
import subprocess
import sys
import termios
import time

import pytest

from gcs_tools.launcher import free_udp_port

LOOPS = ("angular momentum (k_yw)", "attitude (k_eta)", "inertial velocity (k_vI)", "position (k_zeta)")
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b\][^\x07]*\x07|\x1b[()][A-Z0-9]|\x1b[=>]")
ENTER_ALT, LEAVE_ALT = "\x1b[?1049h", "\x1b[?1049l"
HIDE_CURSOR, SHOW_CURSOR = "\x1b[?25l", "\x1b[?25h"


class Terminal:
    """A child process on a 140x40 pseudo-terminal; ``output`` is everything it wrote."""

    def __init__(self, argv: list[str], cols: int = 140, rows: int = 40):
        self.pid, self.fd = pty.fork()
        if self.pid == 0:                                   # child: the pty is its controlling terminal
            env = {**os.environ, "TERM": "xterm-256color", "COLUMNS": str(cols), "LINES": str(rows)}
            env.pop("NO_COLOR", None)
            try:
                os.execve(argv[0], argv, env)
            finally:
                os._exit(127)
        fcntl.ioctl(self.fd, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
        self.output = ""
        self.status: int | None = None

    def read(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            ready, _, _ = select.select([self.fd], [], [], left)
            if not ready:
                continue
            try:
                data = os.read(self.fd, 65536)
            except OSError:                                 # EIO: the child closed the terminal
                return
            if not data:
                return
            self.output += data.decode("utf-8", "replace")

    def read_until(self, predicate, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.read(0.2)
            if predicate(self):
                return True
        return False

    def frames(self) -> list[str]:
        """The screens drawn so far (rich's alternate-screen Live homes the cursor each redraw)."""
        body = self.output.split(ENTER_ALT, 1)[-1].split(LEAVE_ALT, 1)[0]
        return [ANSI.sub("", f) for f in body.split("\x1b[H") if "sectorpilot monitor" in ANSI.sub("", f)]

    def wait(self, timeout_s: float) -> int:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.read(0.2)
                self.status = os.waitstatus_to_exitcode(status)
                return self.status
            self.read(0.1)
        raise AssertionError("the monitor did not exit:\n" + self.output[-2000:])

    def kill(self) -> None:
        if self.status is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass
        os.close(self.fd)


def monitor_argv(*args) -> list[str]:
    return [sys.executable, "-m", "gcs_tools", "monitor", *map(str, args)]


@pytest.mark.sitl(airframe="hummingbird", speed="4", flight="paper")
def test_monitor_shows_the_four_loops_updating_and_ctrl_c_leaves_the_terminal_clean(sitl):
    term = Terminal(monitor_argv("--connect", sitl.gcs_url, "--timeout", "30", "--refresh", "5"))
    try:
        def all_loops_reported(t):
            frames = t.frames()
            return len(frames) >= 2 and all(name in frames[-1] for name in LOOPS) and \
                frames[-1].count("waiting") == 0
        assert term.read_until(all_loops_reported, 40), term.output[-3000:]
        first = term.frames()[-1]
        term.read(2.0)                                      # the paper flight steps at 10 s sim (2.5 s wall)
        second = term.frames()[-1]
        for screen in (first, second):
            assert "sectorpilot monitor" in screen and "setpoint zeta_d" in screen
            assert all(name in screen for name in LOOPS)
            assert re.search(r"mode\s+Hold\b", screen) and "ARMED" in screen   # PX4's name
            assert re.search(r"satisfied|VIOLATED|no excitation", screen)
        assert first != second                              # it refreshes in place
        assert any(c in second for c in "▁▂▃▄▅▆▇█")         # sparklines
        os.write(term.fd, b"\x03")                          # Ctrl-C through the terminal driver (SIGINT)
        assert term.wait(10) == 0, term.output[-2000:]
        tail = term.output[term.output.rindex(LEAVE_ALT):]
        assert term.output.count(ENTER_ALT) == term.output.count(LEAVE_ALT) == 1   # back to the main screen
        assert term.output.rindex(SHOW_CURSOR) > term.output.rindex(HIDE_CURSOR)    # cursor visible again
        assert "Traceback" not in term.output and "stopped" in ANSI.sub("", tail)
    finally:
        term.kill()


def test_monitor_without_a_vehicle_exits_2_after_the_timeout():
    port = free_udp_port()
    t0 = time.monotonic()
    proc = subprocess.run(monitor_argv("--connect", f"udpin:127.0.0.1:{port}", "--timeout", "1"),
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and time.monotonic() - t0 < 20
    assert proc.stderr.strip() == (f"sectorpilot monitor: error: no heartbeat from a vehicle on "
                                   f"udpin:127.0.0.1:{port} within 1 s")
    assert proc.stdout == ""


def test_monitor_waits_with_a_line_on_a_terminal_and_bad_urls_exit_2():
    port = free_udp_port()
    term = Terminal(monitor_argv("--connect", f"udpin:127.0.0.1:{port}", "--timeout", "2"))
    try:
        assert term.read_until(lambda t: "waiting for heartbeat" in t.output, 15), term.output
        assert term.wait(15) == 2
        assert ANSI.sub("", term.output).strip().endswith("within 2 s")
    finally:
        term.kill()
    proc = subprocess.run(monitor_argv("--connect", "nosuchscheme:what", "--timeout", "1"),
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
