"""One pre-training per cache entry when several jobs share the cache (a sweep on a
cluster's shared storage): the first job to claim an entry trains it, the others wait for
it and reuse it."""

from __future__ import annotations

import contextlib
import fcntl
import logging
import os
import time
from collections.abc import Iterator
from pathlib import Path

log = logging.getLogger("torchrl_saev.pretrain")


@contextlib.contextmanager
def claim(entry: Path, *, poll_s: float = 5.0) -> Iterator[None]:
    """Holds an exclusive lock on ``<entry>.lock`` for the block, waiting (with a log line
    naming the entry every minute) while another process holds it.

    POSIX record locks (``fcntl.lockf``) rather than ``flock``: NFS carries them to the
    server, so jobs on several nodes see each other's claim. The operating system
    releases a lock when its process dies, so a job killed while pre-training leaves
    the entry to the next one instead of blocking it; the entry itself is only ever
    written atomically (:func:`~torchrl_saev.artefacts.checkpoint.save_checkpoint`).
    """
    entry.parent.mkdir(parents=True, exist_ok=True)
    path = entry.with_name(entry.name + ".lock")
    with open(path, "a+b") as lock:
        waited, last_log = 0.0, None
        while True:
            try:
                fcntl.lockf(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except OSError:
                if last_log is None or waited - last_log >= 60.0:
                    log.info("another job is pre-training %s; waiting for it", entry)
                    last_log = waited
                time.sleep(poll_s)
                waited += poll_s
        try:
            lock.truncate(0)
            lock.write(f"{os.uname().nodename} {os.getpid()}\n".encode())
            lock.flush()
            yield
        finally:
            fcntl.lockf(lock, fcntl.LOCK_UN)
