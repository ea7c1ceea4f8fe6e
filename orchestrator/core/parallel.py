"""Independent co-simulations on Dask: a local cluster of worker processes, or a running one.

- Local workers: at most one per core, and no more than the memory available holds at
  :data:`WORKER_MEMORY` each (:func:`local_worker_limit`); asking for more is refused
  (:func:`workers_problem`) rather than quietly reduced, since the user asked for a number.
- A running scheduler: its address is checked for its form (:func:`address_problem`), then probed
  (:func:`scheduler_problem`) with a plain socket before Dask talks to it: a refused or timed-out
  connection, an unknown host, or a peer that does not greet as Dask does (Dask reads a frame's
  length from the first bytes and allocates it, so an HTTP server's text would ask for exabytes)
  is one line naming the address, within :data:`SCHEDULER_TIMEOUT`.
- Interrupts: a local cluster starts with no workers, then adds them while this process waits
  where SIGINT and SIGTERM interrupt it (:mod:`orchestrator.core.interrupt`); the cluster is then
  closed, its worker processes with it. The workers start with SIGINT blocked (inherited from the
  cluster's event-loop thread, which blocks it), so a Ctrl-C at the terminal, which reaches the
  whole process group, stops only this process, which closes them.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import socket
import struct
import threading
import time
from pathlib import Path
from typing import Iterator

WORKER_MEMORY = 400e6
"""[bytes] what a local worker process is allowed for: measured at 220-310 MB at its peak
(resident) running a pulse test or a 0.1 s step response (Python, numpy, Dask, FMPy, the FMUs)."""
SCHEDULER_TIMEOUT = 5.0
"""[s] the longest a running scheduler may take to accept the connection, and then to greet."""
WORKER_START_TIMEOUT = 120.0
"""[s] the longest the local workers may take to start."""
ADDRESS_FORMS = "tcp://HOST:PORT, tls://HOST:PORT or HOST:PORT (a running Dask scheduler, e.g. tcp://10.0.0.5:8786)"
"""The forms of a scheduler's address this tool accepts, for messages."""
GREETING_BYTES = 65536
"""The largest greeting taken for Dask's handshake (a scheduler's is under 100 bytes)."""
_ADDRESS = re.compile(r"(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):(?P<port>[0-9]{1,5})")


def address_problem(address: str) -> str | None:
    """Why ``address`` is not a scheduler address of :data:`ADDRESS_FORMS`, or ``None``."""
    match = _ADDRESS.fullmatch(address.strip())
    if match is None:
        return f"expected {ADDRESS_FORMS}"
    if match["scheme"] not in (None, "tcp", "tls"):
        return f"{match['scheme']}:// is not supported here; expected {ADDRESS_FORMS}"
    if not 1 <= int(match["port"]) <= 65535:
        return f"port {match['port']} is not 1 to 65535; expected {ADDRESS_FORMS}"
    return None


def scheduler_problem(address: str, timeout: float | None = None) -> str | None:
    """Why no Dask scheduler answers at ``address``, or ``None`` if one greets as Dask does.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT``.
    timeout : float, optional
        [s] for the name, the connection and (``tcp``) the greeting, each (default :data:`SCHEDULER_TIMEOUT`).

    Returns
    -------
    str or None
        The reason, phrased to follow the address in a message.
    """
    problem = address_problem(address)
    if problem is not None:
        return problem
    timeout = SCHEDULER_TIMEOUT if timeout is None else timeout
    match = _ADDRESS.fullmatch(address.strip())
    host, port = match["host"].strip("[]"), int(match["port"])
    found = _resolve(host, port, timeout)
    if isinstance(found, str):
        return found
    family, sockaddr = found
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.settimeout(timeout)
        try:
            sock.connect(sockaddr)
        except ConnectionRefusedError:
            return "connection refused: nothing listens there (start the scheduler with 'dask scheduler', or leave " \
                   "out --scheduler for a local cluster)"
        except TimeoutError:
            return f"no connection within {timeout:g} s (connection timed out)"
        except OSError as e:
            return f"cannot connect: {e.strerror or e}"
        if match["scheme"] == "tls":
            return None  # Dask's greeting comes after the TLS handshake, which Dask checks itself
        return _greeting_problem(sock, timeout)


def _resolve(host: str, port: int, timeout: float):
    """``(family, sockaddr)`` of ``host``, or why not, within ``timeout`` (a name lookup can hang)."""
    found: list = []

    def look_up():
        try:
            found.append(socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0])
        except OSError as e:
            found.append(f"unknown host {host!r} ({e.strerror or e})")

    thread = threading.Thread(target=look_up, daemon=True)
    thread.start()
    thread.join(timeout)
    if not found:
        return f"the host name {host!r} did not resolve within {timeout:g} s"
    return found[0] if isinstance(found[0], str) else (found[0][0], found[0][4])


def _greeting_problem(sock: socket.socket, timeout: float) -> str | None:
    """Why what the peer sends first is not Dask's handshake (a length, frame lengths, a msgpack
    mapping with ``python`` and ``pickle-protocol``), reading at most :data:`GREETING_BYTES`."""
    import msgpack

    deadline = time.monotonic() + timeout
    received = _receive(sock, 8, deadline)
    total = struct.unpack("<Q", received)[0] if len(received) == 8 else 0
    if 16 <= total <= GREETING_BYTES:
        received += _receive(sock, total, deadline)
    frames = _frames(received[8:]) if len(received) == 8 + total and total >= 16 else None
    if any(_is_handshake(msgpack, frame) for frame in frames or ()):
        return None
    if not received:
        late = time.monotonic() >= deadline
        said = f"sent nothing within {timeout:g} s" if late else "closed the connection at once"
        return f"the server there {said}: not a Dask scheduler, which greets first (an HTTP server waits for a request)"
    received += _receive(sock, 40, min(deadline, time.monotonic() + 0.2)) if len(received) < 40 else b""
    shown = received[:40].decode("ascii", "backslashreplace")
    return f"the server there is not a Dask scheduler: it sent {shown!r}, not Dask's handshake"


def _is_handshake(msgpack, frame: bytes) -> bool:
    try:
        message = msgpack.unpackb(frame)
    except Exception:  # noqa: BLE001 - any frame it cannot decode is simply not a handshake
        return False
    return isinstance(message, dict) and {"python", "pickle-protocol"} <= set(message)


def _receive(sock: socket.socket, n: int, deadline: float) -> bytes:
    """Up to ``n`` bytes, fewer if the peer closes or the ``deadline`` (monotonic) passes."""
    data = b""
    while len(data) < n and (left := deadline - time.monotonic()) > 0:
        sock.settimeout(left)
        try:
            chunk = sock.recv(n - len(data))
        except (TimeoutError, OSError):
            break
        if not chunk:
            break
        data += chunk
    return data


def _frames(body: bytes) -> list[bytes] | None:
    """Dask's frames of a message body (a count, the lengths, the frames), or ``None`` if it is not that."""
    count = struct.unpack_from("<Q", body)[0]
    if not 1 <= count <= 64 or len(body) < 8 * (1 + count):
        return None
    lengths = struct.unpack_from(f"<{count}Q", body, 8)
    if sum(lengths) != len(body) - 8 * (1 + count):
        return None
    frames, start = [], 8 * (1 + count)
    for length in lengths:
        frames.append(body[start:start + length])
        start += length
    return frames


def local_worker_limit() -> tuple[int, str]:
    """The most local workers this machine holds, and why.

    Returns
    -------
    limit : int
        At least 1: the cores this process may use, or fewer if the memory available (the
        machine's, or its control group's limit) holds fewer at :data:`WORKER_MEMORY` each.
    why : str
        ``"2 cores; 23.9 GB of memory available, about 400 MB a worker"``.
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    available = _available_memory()
    by_memory = cores if available is None else int(available // WORKER_MEMORY)
    memory = "" if available is None else (f"; {available / 1e9:.1f} GB of memory available, about "
                                           f"{WORKER_MEMORY / 1e6:.0f} MB a worker")
    return max(1, min(cores, by_memory)), f"{cores} core{'s' if cores != 1 else ''}{memory}"


def _available_memory() -> float | None:
    """[bytes] memory available to new processes (``MemAvailable``, within a cgroup v2 limit), or ``None``."""
    found = []
    try:
        with open("/proc/meminfo") as f:
            found += [float(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:")]
    except OSError:
        pass
    try:
        group = Path("/sys/fs/cgroup")
        limit = (group / "memory.max").read_text().strip()
        if limit != "max":
            found.append(float(limit) - float((group / "memory.current").read_text()))
    except (OSError, ValueError):
        pass
    return min(found) if found else None


def workers_problem(workers: int) -> str | None:
    """Why ``workers`` local workers cannot run here (fewer than 1, more than :func:`local_worker_limit`)."""
    if workers < 1:
        return "must be at least 1"
    limit, why = local_worker_limit()
    if workers > limit:
        return f"this machine holds at most {limit} local worker{'s' if limit != 1 else ''} ({why}); use at most " \
               f"--workers {limit}, or --scheduler for a larger cluster"
    return None


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None,
                timeout: float | None = None) -> Iterator[object]:
    """A ``dask.distributed.Client``: of the cluster at ``scheduler`` if given, else of a local
    cluster of ``workers`` single-threaded processes (default :func:`local_worker_limit`), closed afterwards.

    A local cluster keeps its scratch files, and its workers their temporary folders (the FMUs
    they unzip), in a temporary folder of this process, removed afterwards (or by the next command
    if this one is killed).

    Parameters
    ----------
    workers : int, optional
        Worker processes of a local cluster; ignored with ``scheduler``.
    scheduler : str, optional
        The address of a running scheduler (``tcp://host:8786``) to connect to instead.
    timeout : float, optional
        [s] for each step of connecting to ``scheduler`` (default :data:`SCHEDULER_TIMEOUT`).

    Yields
    ------
    dask.distributed.Client
        Closed, with its local cluster and scratch folder, when the ``with`` block ends.

    Raises
    ------
    ScenarioError
        ``workers`` beyond :func:`workers_problem`, or no Dask scheduler at ``scheduler``.
    """
    from . import interrupt
    from .output import temporary_folder

    if scheduler:
        client, cluster, scratch, before = _remote_client(scheduler, timeout), None, None, None
    else:
        workers = workers or local_worker_limit()[0]
        _refuse("--workers", workers, workers_problem(workers))
        scratch = temporary_folder("dask")
        try:
            cluster, client, before = _local_cluster(workers, scratch)
        except BaseException:
            shutil.rmtree(scratch, ignore_errors=True)
            raise
    try:
        yield client
    except BaseException:  # interrupted, or failed: the workers' work is thrown away, and Dask's complaints
        with interrupt.shielded(), _quiet():
            _close(client, cluster, scratch, before)
        raise
    with interrupt.shielded():  # a signal meanwhile is raised once all is closed
        _close(client, cluster, scratch)
    interrupt.check()


def _close(client, cluster, scratch: Path | None, before: set | None = None) -> None:
    """Close ``client`` and ``cluster``, remove ``scratch``; with ``before`` (this process's children
    that are not the cluster's), kill the cluster's worker processes first: one in the middle of a
    point, or of its start-up, takes seconds to close."""
    if before is not None:
        import psutil

        for child in psutil.Process().children():
            if child.pid not in before:
                with contextlib.suppress(psutil.Error):
                    child.kill()
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()
    if scratch is not None:
        shutil.rmtree(scratch, ignore_errors=True)


def _refuse(option: str, value, message: str | None) -> None:
    if message is not None:
        from .errors import Location, Problem, ScenarioError

        raise ScenarioError([Problem(Location(option, None, str(value)), message)])


def _remote_client(scheduler: str, timeout: float | None):
    """A client of the scheduler at ``scheduler``, probed first, every failure a located problem."""
    timeout = SCHEDULER_TIMEOUT if timeout is None else timeout
    _refuse("--scheduler", scheduler, scheduler_problem(scheduler, timeout))
    import dask
    from dask.distributed import Client

    try:
        with dask.config.set({"distributed.comm.timeouts.connect": f"{timeout}s"}):
            return Client(scheduler.strip(), timeout=timeout)
    except Exception as e:  # noqa: BLE001 - e.g. a Dask worker's address: it greets, but is no scheduler
        _refuse("--scheduler", scheduler, f"not a Dask scheduler, or it did not answer within {timeout:g} s: "
                                          f"{type(e).__name__}: {' '.join(str(e).split())[:200]}")


def _local_cluster(workers: int, scratch: Path):
    """A local cluster of ``workers`` processes, its client, and this process's other children (not
    to be killed with the workers); interrupted while it starts, it is closed again."""
    import logging
    from multiprocessing import resource_tracker

    import dask
    import psutil
    from dask.distributed import Client, LocalCluster

    from . import interrupt
    from .errors import SimulationError

    resource_tracker.ensure_running()  # here: starting it unblocks SIGINT in the thread that starts it
    before = {p.pid for p in psutil.Process().children()} | {getattr(resource_tracker._resource_tracker, "_pid", None)}
    with interrupt.shielded(), _sigint_blocked(), dask.config.set({"temporary-directory": str(scratch)}):
        # the workers' own log records off: a run killed or interrupted leaves them talking to no one,
        # and what fails in a task reaches this process with its future
        cluster = LocalCluster(n_workers=0, threads_per_worker=1, processes=True, dashboard_address=None,
                               local_directory=str(scratch), env={"TMPDIR": str(scratch)},
                               silence_logs=logging.CRITICAL,
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})  # its HTTP routes: any free port
    try:
        interrupt.check()
        cluster.scale(workers)
        try:
            cluster.wait_for_workers(workers, timeout=WORKER_START_TIMEOUT)
        except TimeoutError:
            raise SimulationError("dask", None, f"the local Dask cluster did not start {workers} workers within "
                                                f"{WORKER_START_TIMEOUT:g} s") from None
        return cluster, Client(cluster), before
    except BaseException:
        with interrupt.shielded(), _quiet():
            _close(None, cluster, None, before)
        raise


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Dask's and Tornado's log records off (a cluster closed while its workers were starting says so at length)."""
    import logging

    loggers = [logging.getLogger(name) for name in ("distributed", "tornado", "tornado.application")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this thread while the cluster's event-loop thread starts (which inherits the
    block and passes it on to the worker processes it starts); a SIGINT meanwhile comes after."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
