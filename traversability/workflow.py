"""Glue for the thin Snakemake scripts: logging to the rule's log file and clear failures."""

from __future__ import annotations

import logging
import sys
import traceback

from .errors import ConfigError, InputError


def run_script(main, snakemake) -> None:
    """Run ``main(snakemake)`` with logging to ``snakemake.log[0]``.

    An InputError or ConfigError ends the job with its one-line message (naming the file or
    key at fault) on stderr and in the log; any other exception keeps its traceback.
    """
    log_file = snakemake.log[0] if len(snakemake.log) else None
    handlers = [logging.StreamHandler(sys.stderr)]
    if log_file:
        handlers.append(logging.FileHandler(log_file, mode="w"))
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s: %(message)s",
                        handlers=handlers, force=True)
    log = logging.getLogger(f"rule {snakemake.rule}")
    try:
        main(snakemake)
    except (InputError, ConfigError) as error:
        log.error("%s", error)
        sys.exit(f"error in rule {snakemake.rule}: {error}")
    except Exception:
        log.error("unexpected failure:\n%s", traceback.format_exc())
        raise
