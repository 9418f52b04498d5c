"""The edge between a Snakemake ``script:`` and the pure package: logging and clean failures."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

from . import logs
from .errors import InputError


def run(snakemake: Any, main: Callable[[Any], None]) -> None:
    """Run ``main(snakemake)`` with its log set up; an InputError becomes one message and exit 1.

    Snakemake removes the outputs of a failed job, and every writer in this package is atomic, so
    a failure leaves no partial artifact behind.
    """
    log = logs.setup(snakemake.log[0] if len(snakemake.log) else None)
    start = time.perf_counter()
    try:
        main(snakemake)
    except InputError as exc:
        log.error("%s", exc)
        sys.exit(1)
    except Exception:
        log.exception("stage failed")  # the traceback goes to the rule's log as well
        raise
    log.info("done in %.1f s", time.perf_counter() - start)
