"""
The worker process of traffic_node's lockstep: ``python -m vload_ros.ros.traffic_worker``.

Started by ``traffic_engine.WorkerTraffic``. It reads requests from stdin: a header
(``REQUEST_HEAD``) and a pickle of (generation, path of the setup pickle). The setup is the
traffic description, the road, dt and the tyre law. For each, the worker starts a
``TrafficSim`` and writes its steps to stdout, one record each
(``traffic_engine.encode_record``), from step 0 on, as far ahead as the pipe holds. Between
steps it looks for a new request. It ends at the end of its input, or when its reader goes.

The worker runs in its own session, and ignores SIGINT and SIGTERM: the node ends it by closing
its input (also when the node dies).
"""
from __future__ import annotations

import fcntl
import os
import pickle
import select
import signal
import sys

from .traffic_engine import encode_record, LocalTraffic, PIPE_BYTES, REQUEST_HEAD, StepRecord

#: Steps that share one road lookup (``TrafficSim.run``) between looks for a request.
BLOCK_STEPS = 10
#: fcntl's F_SETPIPE_SZ (Linux).
_F_SETPIPE_SZ = 1031


def _read_exactly(fd: int, size: int) -> bytes | None:
    """Read ``size`` bytes from ``fd``; None at the end of the input."""
    parts, left = [], size
    while left:
        data = os.read(fd, left)
        if not data:
            return None
        parts.append(data)
        left -= len(data)
    return b''.join(parts)


def _read_request(fd: int):
    """Return (generation, setup) of the next request; None at the end of the input."""
    head = _read_exactly(fd, REQUEST_HEAD.size)
    body = head and _read_exactly(fd, REQUEST_HEAD.unpack(head)[0])
    if body is None:
        return None
    generation, path = pickle.loads(body)
    with open(path, 'rb') as f:
        return generation, pickle.load(f)


def _write(fd: int, generation: int, record: StepRecord) -> None:
    view = memoryview(encode_record(generation, record))
    while view:
        view = view[os.write(fd, view):]


def serve(fd_in: int, fd_out: int) -> None:
    """Answer the requests of ``fd_in`` on ``fd_out`` until the input ends."""
    poll = select.poll()
    poll.register(fd_in, select.POLLIN)
    engine = LocalTraffic()
    request = _read_request(fd_in)
    while request is not None:
        request = _run(engine, request, poll, fd_in, fd_out)


def _run(engine: LocalTraffic, request, poll, fd_in: int, fd_out: int):
    """Write the steps of one run until the next request; return it (None: the input ended)."""
    generation, setup = request
    _write(fd_out, generation, engine.start(*setup))
    while True:
        for record in engine.run(BLOCK_STEPS):
            _write(fd_out, generation, record)
            if poll.poll(0):
                # A new run, or the end of the input (a hang-up): this run stops here.
                return _read_request(fd_in)


def main() -> int:
    """Entry point of the worker process; returns the exit code."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    try:
        fcntl.fcntl(1, _F_SETPIPE_SZ, PIPE_BYTES)
    except OSError:
        pass                # the default pipe: fewer steps ahead, the same records
    try:
        serve(0, 1)
    except BrokenPipeError:
        pass                # the node went
    return 0


if __name__ == '__main__':
    sys.exit(main())
