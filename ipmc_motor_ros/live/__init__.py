"""The live view: the motor's state on a Foxglove WebSocket, without a ROS install.

``channels`` and ``controls`` are pure (no foxglove, no ROS): the JSON messages of the
plottable channels, shaped as the ROS messages sim_node publishes (so that one layout
plots a live run and a bag alike), and the parameters a client may change with their
checks. ``server`` (imports ``foxglove``) serves them and the 3D scene (``scene``), and is
imported only when a live view is asked for. ``layout`` builds the shipped Foxglove layout
(``config/foxglove_layout.json``). See docs/live.md.
"""

import importlib.util


def sdk_missing() -> str:
    """Return why a live view cannot start without importing it ('' when it can).

    A ROS install's rosdep knows no ``foxglove-sdk``: it is pip-installed beside it.
    """
    if importlib.util.find_spec('foxglove') is None:
        return ('the live view needs the foxglove-sdk package, which is not installed '
                '(pip install foxglove-sdk; requirements.txt has the tested version)')
    return ''
