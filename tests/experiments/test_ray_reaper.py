"""The watcher that stops what a local Ray cluster leaves when its driver is SIGKILLed
(issue 21, item 7): here with a stand-in driver whose child sleeps, no Ray needed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from ocgp.experiments.sweep import ray_reaper

DRIVER = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
print(child.pid, flush=True)
time.sleep(600)
"""


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _gone(pid: int, within_s: float) -> bool:
    end = time.monotonic() + within_s
    while time.monotonic() < end:
        if not _running(pid):
            return True
        time.sleep(0.1)
    return False


def test_the_drivers_leftovers_are_stopped_when_it_is_killed() -> None:
    driver = subprocess.Popen([sys.executable, "-c", DRIVER], stdout=subprocess.PIPE, text=True)
    assert driver.stdout is not None
    child = int(driver.stdout.readline())
    reaper = ray_reaper.start(driver.pid)
    try:
        assert reaper.stdout is not None
        assert reaper.stdout.readline().strip() == b"watching"  # it has seen the child
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait()
        assert _gone(child, 20.0), "the killed driver's child lives on"
        assert reaper.wait(timeout=20.0) == 0
    finally:
        for pid in (child, driver.pid):
            if _running(pid):
                os.kill(pid, signal.SIGKILL)
        reaper.kill()


def test_the_watcher_stopped_with_its_driver_alive_touches_nothing() -> None:
    driver = subprocess.Popen([sys.executable, "-c", DRIVER], stdout=subprocess.PIPE, text=True)
    assert driver.stdout is not None
    child = int(driver.stdout.readline())
    reaper = ray_reaper.start(driver.pid)
    try:
        time.sleep(4 * ray_reaper.POLL_S)
        reaper.terminate()  # what the sweep does once it has shut its cluster down
        reaper.wait(timeout=20.0)
        assert _running(child)
    finally:
        os.kill(child, signal.SIGKILL)
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait()
