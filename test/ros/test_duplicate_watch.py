"""DuplicateWatch's judgement of namesakes, on a graph the test writes (no DDS)."""

import pytest

from ipmc_motor_ros.ros.params import StartupError
from ipmc_motor_ros.ros.runtime import (
    DUPLICATE_WINDOW_S,
    MARK_PREFIX,
    MARK_WAIT_S,
    DuplicateWatch,
)


class Graph:
    """A node's view of the graph: namesakes (``others``) and topic names."""

    def __init__(self):
        self.others = 0
        self.topics = []
        self.warnings = []

    def get_fully_qualified_name(self):
        return '/driver_node'

    def get_name(self):
        return 'driver_node'

    def get_namespace(self):
        return '/'

    def create_publisher(self, *args):
        self.mine = args[1]

    def get_topic_names_and_types(self):
        return [(t, ['std_msgs/msg/Empty']) for t in [self.mine, *self.topics]]

    def get_node_names_and_namespaces(self):
        return [('driver_node', '/')] * (1 + self.others)

    def get_logger(self):
        outer = self

        class Log:
            def warn(self, text):
                outer.warnings.append(text)
        return Log()


def mark(t_ns, pid):
    return f'{MARK_PREFIX}driver_node/t{t_ns}_p{pid}'


def test_a_younger_namesake_whose_mark_leaves_first_does_not_stop_the_older():
    # seen under load in a full run: the refused younger one's mark left the graph more
    # than MARK_WAIT_S before its node, and the older one took it for a foreign node
    g = Graph()
    w = DuplicateWatch(g, 0.0)
    g.others, g.topics = 1, [mark(w.key[0] + 5, 4242)]
    assert not w._younger(0.1)                   # a younger one of ours: it stops
    g.topics = []                                # its mark goes, its node lingers
    for t in (0.2, 0.2 + MARK_WAIT_S, 0.2 + 3 * MARK_WAIT_S):
        assert not w._younger(t)
    # one that stays 4 mark waits after its mark went is no longer taken for leaving: a
    # node without a mark, refused after the mark wait, even past the start window
    t = 0.2 + 4 * MARK_WAIT_S
    assert not w._younger(t)
    assert w._younger(t + 1.5 * MARK_WAIT_S)
    # and one taken for leaving at the end of the start window is still judged after it
    # (not merely warned of)
    g2 = Graph()
    w2 = DuplicateWatch(g2, 0.5 - DUPLICATE_WINDOW_S)   # (its window ends at t = 0.5)
    g2.others, g2.topics = 1, [mark(w2.key[0] + 5, 4243)]
    w2.look(0.0)
    g2.topics = []
    with pytest.raises(StartupError, match='without the start mark'):
        for k in range(1, 60):
            w2.look(0.25 * k)
    assert g2.warnings == []


def test_a_namesake_never_marked_is_foreign_after_the_mark_wait():
    g = Graph()
    w = DuplicateWatch(g, 0.0)
    g.others = 1
    assert not w._younger(0.0)
    assert w._younger(MARK_WAIT_S)
    with pytest.raises(StartupError, match='without the start mark'):
        w.refuse()


def test_an_older_mark_stops_this_node_and_names_its_process():
    g = Graph()
    w = DuplicateWatch(g, 0.0)
    g.others, g.topics = 1, [mark(w.key[0] - 2_000_000_000, 77)]
    assert w._younger(0.0)
    with pytest.raises(StartupError, match=r'process 77 on its host, started 2\.0 s before'):
        w.refuse()
