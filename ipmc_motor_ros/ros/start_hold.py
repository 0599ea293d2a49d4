"""sim_node's ``wait_for_subscribers``: the physics held at t = 0 until a recorder reads.

Held until one node subscribes to every state topic (and /clock when published) and
every writer has matched every reader the graph shows, or the wait runs out: so that a
bag holds the run from its start. robot_state_publisher on joint_states or a driver on
encoder alone do not start it. Pure: the node hands in what the graph shows.
"""

from __future__ import annotations

from typing import Mapping


class StartHold:
    """The hold of one start (armed once: at start, or a managed node's first activate)."""

    def __init__(self, wait_s: float) -> None:
        self.wait_s = float(wait_s)
        self._armed = self.wait_s > 0
        self.until: float | None = None           # the deadline while held

    def arm(self, now_s: float) -> None:
        """Start the deadline (the first call only)."""
        if self._armed:
            self._armed = False
            self.until = now_s + self.wait_s

    def judge(self, now_s: float,
              topics: Mapping[str, tuple[set[str], bool]]) -> tuple[bool, str, str]:
        """Return ``(held, level, line)``: whether still held, and what to log on release.

        ``topics``: per state topic, the readers' node names and whether its writer has
        matched every one of them. ``level`` is 'info' (a reader of everything), 'warn'
        (the wait ran out) or '' (nothing to say).
        """
        if self.until is None:
            return False, '', ''
        readers: set[str] | None = None
        matched = True
        for subs, all_matched in topics.values():
            readers = set(subs) if readers is None else readers & subs
            matched = matched and all_matched
        if readers and matched:
            self.until = None
            return False, 'info', (f'{", ".join(sorted(readers))} subscribes to every state '
                                   'topic: starting')
        if now_s >= self.until:
            self.until = None
            none = sorted(t for t, (subs, _) in topics.items() if not subs)
            return False, 'warn', (f'starting after wait_for_subscribers {self.wait_s:g} s '
                                   'with no node subscribed to every state topic'
                                   + (f' (none on {", ".join(none)})' if none else ''))
        return True, '', ''
