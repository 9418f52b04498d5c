"""Logging for stage scripts: messages and progress go to the rule's log, bars to a terminal."""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")
log = logging.getLogger("landmarkdb")


def setup(log_path: str | None) -> logging.Logger:
    """Send landmarkdb log records to ``log_path`` (the rule's log) and to stderr."""
    log.setLevel(logging.INFO)
    log.handlers.clear()
    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s", "%H:%M:%S")
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path:
        handlers.append(logging.FileHandler(log_path, mode="w"))
    for h in handlers:
        h.setFormatter(fmt)
        log.addHandler(h)
    return log


def progress(items: Iterable[T], total: int, desc: str, every: int | None = None) -> Iterator[T]:
    """Iterate with a tqdm bar on a terminal and a log line every ``every`` items (~10 % steps)."""
    step = every or max(1, total // 10)
    bar = tqdm(total=total, desc=desc, disable=not sys.stderr.isatty(), leave=False)
    for n, item in enumerate(items, 1):
        yield item
        bar.update(1)
        if n % step == 0 or n == total:
            log.info("%s: %d/%d", desc, n, total)
    bar.close()
