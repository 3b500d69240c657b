"""
A worker plugin for the embedded LocalCluster of vload-sweep: quiet worker shutdown.

A worker that closes while its heartbeat to the scheduler is in flight closes that heartbeat's
connection itself, and logs the failure with a traceback (distributed 2026.11, seen at the end
of a sweep on a loaded machine). :class:`QuietClose` drops that one record while the worker is
closing. The same failure while the worker runs is still logged.
"""
from __future__ import annotations

import logging

from distributed import WorkerPlugin
from distributed.core import Status

HEARTBEAT_FAILED = 'Failed to communicate with scheduler during heartbeat'
_CLOSING = (Status.closing, Status.closed, Status.closing_gracefully)


class _WhileClosing(logging.Filter):
    """Drop the heartbeat failure of ``worker`` once it is closing."""

    def __init__(self, worker) -> None:
        super().__init__()
        self.worker = worker

    def filter(self, record: logging.LogRecord) -> bool:  # noqa: A003 (logging.Filter API)
        return not (str(record.msg).startswith(HEARTBEAT_FAILED)
                    and self.worker.status in _CLOSING)


class QuietClose(WorkerPlugin):
    """Install :class:`_WhileClosing` on the ``distributed.worker`` logger of each worker."""

    name = 'vload-quiet-close'

    def setup(self, worker) -> None:
        """Add the filter for ``worker``."""
        logging.getLogger('distributed.worker').addFilter(_WhileClosing(worker))
