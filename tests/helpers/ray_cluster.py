"""A throwaway Ray cluster on this machine, for the tests of ``--ray``.

``RayCluster.start(nodes=2)`` runs ``ray start --head`` on a free port of 127.0.0.1 (Ray names
the node by this machine's own address, which the kernel routes through the loopback device) and
``ray start --address=...`` for each further node, one CPU each, no dashboard, usage statistics
off, a token of its own (``RAY_AUTH_TOKEN_PATH``), its session files in a fresh short folder
(``--temp-dir``: Ray's socket paths must stay short). ``env`` is what a process needs to use it.
``stop()`` ends exactly that cluster: the processes whose command line names its folder, and
their children, by pid (``ray stop`` would stop every Ray cluster of this machine).
(tests/conftest.py puts this folder on sys.path.)
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = ["RayCluster", "free_port"]

RAY = str(Path(sys.executable).parent / "ray")
#: seconds a `ray start` may take on a busy 2-core machine
START_TIMEOUT_S = 180


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _children() -> dict[int, list[int]]:
    """pid -> the pids of its children, from /proc."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, ValueError, IndexError):
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(stat.parent.name))
    return children


def _command_line(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


@dataclass
class RayCluster:
    """A cluster started by ``start``; ``address`` is its head's ``127.0.0.1:PORT``."""

    temp_dir: Path
    port: int
    env: dict[str, str]

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.port}"

    @classmethod
    def start(cls, nodes: int = 2, object_store_mb: int = 100) -> RayCluster:
        """The head and ``nodes - 1`` more nodes, one CPU each; every node is up when it returns."""
        temp = Path(tempfile.mkdtemp(prefix="ur", dir="/tmp"))
        (temp / "token").write_text(secrets.token_hex(32) + "\n")
        env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
        env.update(RAY_AUTH_TOKEN_PATH=str(temp / "token"), RAY_USAGE_STATS_ENABLED="0")
        cluster = cls(temp, free_port(), env)
        common = ["--num-cpus=1", f"--temp-dir={temp}", f"--object-store-memory={object_store_mb << 20}",
                  "--disable-usage-stats"]
        try:
            cluster._ray("start", "--head", f"--port={cluster.port}", "--node-ip-address=127.0.0.1",
                         "--include-dashboard=false",
                         f"--dashboard-agent-listen-port={free_port()}", *common)
            for _ in range(nodes - 1):
                cluster._ray("start", f"--address={cluster.address}", f"--dashboard-agent-listen-port={free_port()}",
                             *common)
            cluster.wait_for_nodes(nodes)
        except BaseException:
            cluster.stop()
            raise
        return cluster

    def _ray(self, *args: str) -> None:
        res = subprocess.run([RAY, *args], env=self.env, capture_output=True, text=True, timeout=START_TIMEOUT_S)
        if res.returncode != 0:
            raise RuntimeError(f"ray {' '.join(args)} failed ({res.returncode}): {res.stdout[-2000:]}"
                               f"{res.stderr[-2000:]}")

    def python(self, source: str, timeout: float = 120) -> str:
        """Run ``source`` in a Python process connected to the cluster (``ray`` imported and
        initialised); its stdout."""
        prologue = ("import logging, ray\n"
                    f"ray.init(address={self.address!r}, log_to_driver=False, logging_level=logging.ERROR)\n")
        res = subprocess.run([sys.executable, "-c", prologue + source], env=self.env, capture_output=True,
                             text=True, timeout=timeout)
        if res.returncode != 0:
            raise RuntimeError(f"cluster python failed ({res.returncode}): {res.stderr[-3000:]}")
        return res.stdout

    def wait_for_nodes(self, count: int, timeout: float = 60) -> None:
        """Until ``count`` nodes are alive (AssertionError after ``timeout`` seconds)."""
        deadline = time.monotonic() + timeout
        while True:
            alive = int(self.python("print(sum(1 for n in ray.nodes() if n['Alive']))").strip())
            if alive >= count:
                return
            assert time.monotonic() < deadline, f"{alive} of {count} Ray nodes up after {timeout} s"
            time.sleep(1)

    def actor_pids(self, class_part: str = "MapWorker") -> list[int]:
        """The pids of the live actors whose class name contains ``class_part`` (Ray's actor table)."""
        out = self.python("import ray._private.state as s\n"
                          "print(' '.join(str(a['Pid']) for a in s.actors().values()\n"
                          f"               if a['State'] == 'ALIVE' and {class_part!r} in a['ActorClassName']))")
        return [int(p) for p in out.split()]

    def pids(self) -> list[int]:
        """This cluster's processes: those whose command line names its folder, and their descendants."""
        roots = [int(p.name) for p in Path("/proc").glob("[0-9]*") if str(self.temp_dir) in _command_line(int(p.name))]
        children, found, todo = _children(), set(), list(roots)
        while todo:
            pid = todo.pop()
            if pid not in found and pid != os.getpid():
                found.add(pid)
                todo += children.get(pid, [])
        return sorted(found)

    def kill(self, sig: int = signal.SIGKILL) -> None:
        """Send ``sig`` to every process of the cluster (the head gone: all of it, with one node)."""
        for pid in self.pids():
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)

    def stop(self) -> None:
        """End the cluster's processes (SIGTERM, then SIGKILL what is left after 10 s) and remove its folder."""
        self.kill(signal.SIGTERM)
        deadline = time.monotonic() + 10
        while self.pids() and time.monotonic() < deadline:
            time.sleep(0.2)
        self.kill(signal.SIGKILL)
        shutil.rmtree(self.temp_dir, ignore_errors=True)
