"""replay_node's settings: which bag, how fast, what to publish; ROS-free.

Every one read-only; defaults in ``config/replay_node.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..model import limits as lim
from .schema import Settings, setting


@dataclass(frozen=True)
class ReplaySettings(Settings):
    """Every replay_node parameter."""

    NODE = 'replay_node'

    bag: str = setting('bag', 'bag directory or .mcap file to replay (required)',
                       read_only=True)
    rate: float = setting('rate', 'playback speed factor', '',
                          *lim.REPLAY_RATE_RANGE, read_only=True)
    loop: bool = setting('loop', 'start over at the end', read_only=True)
    start_offset_s: float = setting('start_offset', 'skip this much of the bag', 's',
                                    *lim.RUN_LENGTH_RANGE_S, read_only=True)
    topics: tuple[str, ...] = setting(
        'topics', "recorded topics to replay ('' entries ignored; none: all)",
        read_only=True, blank_entries=True)
    remap: tuple[str, ...] = setting('remap', "from:=to renames of recorded topics ('' "
                                     'entries ignored)', read_only=True, blank_entries=True)
    publish_clock: bool = setting('publish_clock', 'publish /clock (bag time) when the bag '
                                  'has no /clock', read_only=True)
    clock_rate_hz: float = setting('clock_rate', 'generated /clock rate', 'Hz',
                                   *lim.CLOCK_RATE_RANGE_HZ,
                                   read_only=True)
    delay_s: float = setting('delay', 'wait this long after creating the publishers', 's',
                             *lim.REPLAY_DELAY_RANGE_S, read_only=True)
    wait_for_matched_s: float = setting(
        'wait_for_matched', 'wait up to this long until every publisher has a subscriber '
        '(0: no wait)', 's', *lim.TIMEOUT_RANGE_S, read_only=True)

    def cross_check(self) -> tuple[str, tuple[str, ...]]:
        """Return why a ``remap`` entry is not ``from:=to``, or ''."""
        for item in self.remap:
            if item and not _remap(item):
                return f'bad remap {item!r}: expected from:=to', ('remap',)
        return '', ()

    @property
    def remaps(self) -> dict[str, str]:
        """Return ``{recorded: published}`` of ``remap`` (relative names get a ``/``)."""
        return dict(pair for item in self.remap if item and (pair := _remap(item)))


def _remap(item: str) -> tuple[str, str] | None:
    """Return ``(recorded, published)`` of one ``from:=to``, or None if it is not one."""
    if ':=' not in item:
        return None
    src, dst = (s.strip() for s in item.split(':=', 1))
    if not src or not dst:
        return None
    return (src if src.startswith('/') else '/' + src), dst
