"""
Where traffic_node's steps are computed: in the node, or in a worker process (lockstep).

Both engines hand the node one :class:`StepRecord` per step: the step's points (the bytes of
``contact/loads``), the vehicles that entered and left, and the running counts of the
diagnostics. :func:`step_record` makes it from a ``TrafficSim``; both engines use it.

* :class:`LocalTraffic` steps a ``TrafficSim`` in the node's own thread (real time, and
  ``per_vehicle_topics``: those need the sim's vehicles and loads).
* :class:`WorkerTraffic` runs the ``TrafficSim`` in ``python -m vload_ros.ros.traffic_worker``
  (``ros.traffic_worker``). The worker computes the steps ahead while the node publishes, so
  lockstep uses two cores. Its numbers are the same: the same code on the same inputs.
"""
from __future__ import annotations

import dataclasses
import os
import pickle
import struct
import subprocess
import sys
import tempfile
from typing import Iterator, NamedTuple

from .traffic_messages import POINT_STEP, PointBuffer
from ..cli.common import ONE_BLAS_THREAD
from ..core.traffic import TrafficSim, vehicle_record


class TrafficCounts(NamedTuple):
    """Running counts of a traffic: vehicles and tyres on the road, entered, left, lift-offs."""

    on_road: int = 0
    tyres: int = 0
    entered: int = 0
    left: int = 0
    lift_offs: int = 0


@dataclasses.dataclass
class StepRecord:
    """
    One step of a traffic, as the node publishes it.

    ``step`` (from the traffic's start), ``points`` (``traffic_messages.POINT_DTYPE`` bytes, one
    per tyre on the road), ``entered`` (the ``vehicle_record`` of each vehicle that entered at
    this step), ``left`` (the ids whose last sample was the step before), ``counts``.
    """

    step: int
    points: bytes
    entered: list
    left: list
    counts: TrafficCounts


def step_record(sim: TrafficSim, points: PointBuffer) -> StepRecord:
    """Return the record of ``sim``'s current step (``points`` fills the point bytes)."""
    desc = sim.desc
    counts = TrafficCounts(sim.size, sim.tyres, sim.entered_total, sim.left_total,
                           sim.lift_off_events)
    return StepRecord(sim.step_count, points.fill(sim.loads()).tobytes(),
                      [vehicle_record(v, desc.vclass(v.vclass).preset) for v in sim.entered],
                      [v.vid for v in sim.left], counts)


class LocalTraffic:
    """The traffic stepped in the calling thread: ``start`` a run, then ``run`` its steps."""

    def __init__(self) -> None:
        self.sim: TrafficSim | None = None
        self._points = PointBuffer()

    def start(self, desc, road, dt: float, unilateral: bool) -> StepRecord:
        """Start the traffic afresh on ``road``; return its step 0."""
        self.sim = TrafficSim(desc, road, dt, unilateral)
        return step_record(self.sim, self._points)

    def run(self, steps: int) -> Iterator[StepRecord]:
        """Yield the records of the next ``steps`` steps."""
        sim, points = self.sim, self._points
        for _ in sim.run(steps):
            yield step_record(sim, points)

    def close(self) -> None:
        """Nothing to release."""


#: Record header: generation, step, points, bytes of the vehicle changes, the counts (5).
RECORD_HEAD = struct.Struct('<IqIIIIIII')
#: Request header: bytes of the pickled request that follows.
REQUEST_HEAD = struct.Struct('<I')
#: Size of the worker's output pipe (the steps it may compute ahead), bytes.
PIPE_BYTES = 1 << 20


def encode_record(generation: int, record: StepRecord) -> bytes:
    """Return ``record`` of run ``generation`` as the worker writes it (``_read`` reads it)."""
    meta = pickle.dumps((record.entered, record.left)) if record.entered or record.left else b''
    head = RECORD_HEAD.pack(generation, record.step, len(record.points) // POINT_STEP, len(meta),
                            *record.counts)
    return b''.join((head, meta, record.points))


class WorkerError(RuntimeError):
    """The worker process ended or sent a record it should not have."""


class WorkerTraffic:
    """
    The traffic stepped in a worker process (see the module docstring).

    The process starts at construction (its imports overlap the node's start-up). ``start``
    numbers the run (its generation) and hands the worker the setup in a temporary file
    (pickle); the records of an earlier run still in the pipe are read and dropped.
    """

    def __init__(self) -> None:
        package_root = os.path.dirname(os.path.dirname(os.path.dirname(__file__)))
        env = dict(ONE_BLAS_THREAD, **os.environ)     # tiny matrices: more threads only spin
        env['PYTHONPATH'] = os.pathsep.join(
            p for p in (package_root, env.get('PYTHONPATH', '')) if p)
        self._proc = subprocess.Popen(
            [sys.executable, '-m', 'vload_ros.ros.traffic_worker'], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, env=env, bufsize=PIPE_BYTES, close_fds=True,
            # Its own session: a Ctrl-C to the node's group does not interrupt its imports.
            start_new_session=True)
        self._generation = 0
        self._setup_path: str | None = None

    def start(self, desc, road, dt: float, unilateral: bool) -> StepRecord:
        """Start the traffic afresh on ``road`` in the worker; return its step 0."""
        self._generation += 1
        self._remove_setup()
        fd, self._setup_path = tempfile.mkstemp(prefix='vload_traffic_', suffix='.pickle')
        with os.fdopen(fd, 'wb') as f:
            pickle.dump((desc, road, float(dt), bool(unilateral)), f, pickle.HIGHEST_PROTOCOL)
        data = pickle.dumps((self._generation, self._setup_path))
        try:
            self._proc.stdin.write(REQUEST_HEAD.pack(len(data)) + data)
            self._proc.stdin.flush()
        except OSError:
            raise self._ended() from None
        while True:
            record = self._read()
            if record is not None:
                self._remove_setup()
                return record

    def run(self, steps: int) -> Iterator[StepRecord]:
        """Yield the records of the next ``steps`` steps."""
        for _ in range(steps):
            record = self._read()
            if record is None:
                raise WorkerError('traffic worker: a record of an earlier run after the start '
                                  'of this one')
            yield record

    def _read(self) -> StepRecord | None:
        """Read one record; None if it belongs to an earlier run."""
        gen, step, n, nmeta, *counts = RECORD_HEAD.unpack(self._exactly(RECORD_HEAD.size))
        meta = self._exactly(nmeta) if nmeta else None
        points = self._exactly(n * POINT_STEP)
        if gen != self._generation:
            return None
        came, went = pickle.loads(meta) if meta else ([], [])
        return StepRecord(step, points, came, went, TrafficCounts(*counts))

    def _exactly(self, size: int) -> bytes:
        data = self._proc.stdout.read(size)
        if len(data) != size:
            raise self._ended()
        return data

    def _ended(self) -> WorkerError:
        """Return the error of a worker whose output ended: how it ended."""
        try:
            code = self._proc.wait(5.0)
        except subprocess.TimeoutExpired:
            return WorkerError('traffic worker: its output ended, the process still runs')
        if code < 0:
            return WorkerError(f'traffic worker killed by signal {-code}')
        return WorkerError(f'traffic worker ended with exit code {code} (its error is above)')

    def _remove_setup(self) -> None:
        if self._setup_path is not None:
            try:
                os.unlink(self._setup_path)
            except FileNotFoundError:
                pass
            self._setup_path = None

    def close(self, timeout: float = 2.0) -> None:
        """End the worker: it stops at the end of its input; killed after ``timeout`` s."""
        proc = self._proc
        try:
            proc.stdin.close()
        except OSError:
            pass
        # A worker blocked on a full pipe sees its reader go.
        proc.stdout.close()
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        self._remove_setup()
