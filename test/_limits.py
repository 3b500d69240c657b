"""Shared guard of the hostile-input tests: fail instead of hanging."""
import contextlib
import signal


@contextlib.contextmanager
def time_limit(seconds):
    """Fail (raise TimeoutError) if the block runs or blocks longer than ``seconds`` (s)."""
    def expire(signum, frame):
        raise TimeoutError(f'took more than {seconds} s')
    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
