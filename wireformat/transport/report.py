"""What a process's listening sockets accepted and dropped, written to its log.

Every listening transport (a :class:`StreamServer`, a :class:`BroadcastPeer`) registers its
:class:`TransportStats` here under a label such as ``tcp:4444`` or ``udp:4445`` while it is
open. :func:`log_all` writes one ``transport stats`` line per socket; the event loop runner
calls it every ``RCLL_TRANSPORT_STATS_INTERVAL`` seconds (default 30; 0: never), and each
transport writes a last line (``final: true``) when it closes. So what a service dropped is
visible from outside the process, in its structured JSON log (``--log-file``), without any
service doing more than using the shared transports.
"""

from __future__ import annotations

import asyncio
import logging
import os

from wireformat.transport.common import TransportStats

logger = logging.getLogger("wireformat.transport")

EVENT = "transport stats"
INTERVAL_VARIABLE = "RCLL_TRANSPORT_STATS_INTERVAL"
DEFAULT_INTERVAL = 30.0

_open: dict[str, TransportStats] = {}


def register(label: str, stats: TransportStats) -> None:
    """``stats`` belong to the listening socket ``label`` from now on."""
    _open[label] = stats


def unregister(label: str, stats: TransportStats) -> None:
    """The socket closed: write its last line and forget it."""
    if _open.get(label) is stats:
        del _open[label]
    log_stats(label, stats, final=True)


def open_sockets() -> dict[str, TransportStats]:
    return dict(_open)


def log_stats(label: str, stats: TransportStats, *, final: bool = False) -> None:
    fields = {"socket": label, **stats.as_dict(), "final": final}
    logger.info("%s: %s", EVENT, fields, extra={"rcll_event": EVENT, "rcll_fields": fields})


def log_all() -> None:
    """One line for every open listening socket."""
    for label, stats in list(_open.items()):
        log_stats(label, stats)


def interval_from_environment() -> float:
    """Seconds between reports (``RCLL_TRANSPORT_STATS_INTERVAL``); 0 means never."""
    text = os.environ.get(INTERVAL_VARIABLE, "")
    try:
        value = float(text) if text else DEFAULT_INTERVAL
    except ValueError:
        return DEFAULT_INTERVAL
    return value if value > 0 else 0.0


async def report_periodically(interval: float) -> None:
    """Write :func:`log_all` every ``interval`` seconds until cancelled."""
    while True:
        await asyncio.sleep(interval)
        log_all()
