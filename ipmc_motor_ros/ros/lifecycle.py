"""Managed (lifecycle) variants of the nodes: the same node, built by its transitions.

``managed(NodeClass)`` returns a class that is both the node and an rclpy
``LifecycleNode`` (the standard ``lifecycle_msgs`` services: ``~/change_state``,
``~/get_state``, ``~/get_available_transitions``, ...). Constructed, it is *unconfigured*:
no parameters beyond rclpy's, no topics. The transitions:

* configure: the node's ``_build()``: parameters declared and read, the model loaded, its
  topics, services and timers created, inactive (a build that fails: FAILURE, logged);
* activate / deactivate: the node's ``set_active(True / False)`` (the sim runs physics and
  publishes, or neither; the driver drives, or publishes 0 V once and then nothing);
* cleanup and shutdown: every topic, service and timer made since configure (by the build,
  or at run time, as a timer for a new rate) is destroyed and the model dropped. The
  parameters stay declared (they are the node's: set them while unconfigured and the next
  configure reads them; one still at the default it was declared with takes the default
  of the model configured next, as when another ``model_config`` was set).

Diagnostics follow the topics: 1 Hz while active, nothing while inactive or unconfigured.
"""

from __future__ import annotations

from typing import Any

from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn


def _entities(node: Any) -> set[tuple[str, int]]:
    return {(kind, id(e)) for kind in ('publishers', 'subscriptions', 'services', 'timers',
                                       'clients')
            for e in getattr(node, kind)}


class ManagedMixin:
    """The lifecycle callbacks over a node's ``_build`` / ``set_active``."""

    MANAGED = True

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Build the node, inactive."""
        before = _entities(self)
        self._active = False            # built inactive: nothing advertised to publish yet
        try:
            self._build()
        except Exception as exc:  # noqa: BLE001  (a build that fails is a FAILURE, logged)
            self.get_logger().error(f'configure failed: {type(exc).__name__}: {exc}')
            self._release(before)
            return TransitionCallbackReturn.FAILURE
        self._before = before           # all made since is the build's (also at run time)
        self._made = True
        self._active = False
        self.get_logger().info('configured (inactive)')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        """Start it."""
        self.set_active(True)
        self.get_logger().info('activated')
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        """Stop it."""
        self.set_active(False)
        self.get_logger().info('deactivated')
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        """Release what the build made."""
        self._release()
        self.get_logger().info('cleaned up (unconfigured)')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        """Stop and release, from any state."""
        if getattr(self, '_made', None) is not None:
            if self._active:
                self.set_active(False)
            self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_exit(self) -> None:
        """At process exit (spin_node): deactivate what is active (the driver: 0 V)."""
        if getattr(self, '_made', None) is not None and self._active:
            self.set_active(False)

    def _release(self, before: set[tuple[str, int]] | None = None) -> None:
        """Destroy every topic, service and timer made since configure began; drop the model.

        The build's, and those made at run time (a new timer for a new rate).
        """
        stop_live = getattr(self, 'stop_live', None)
        if stop_live is not None:
            stop_live()                 # (sim_node's live view: its port freed)
        made = _entities(self) - (self._before if before is None else before)
        for kind, destroy in (('timers', self.destroy_timer),
                              ('subscriptions', self.destroy_subscription),
                              ('services', self.destroy_service),
                              ('clients', self.destroy_client),
                              ('publishers', self.destroy_publisher)):
            for e in list(getattr(self, kind)):
                if (kind, id(e)) in made:
                    destroy(e)
        for remove, cb in ((self.remove_on_set_parameters_callback, '_on_set_parameters'),
                           (self.remove_post_set_parameters_callback, '_after_set_parameters')):
            try:
                remove(getattr(self, cb))
            except ValueError:          # not added: the build failed before it
                pass
        for name in ('_sim', '_drive', '_pending_sim', '_pending_cfg', '_markers'):
            if hasattr(self, name):
                setattr(self, name, None)
        self.__dict__.pop('_enabled_when_active', None)   # the next configure: start_enabled
        self._made = None
        self._active = False


def managed(node_class: type) -> type:
    """Return the lifecycle variant of ``node_class`` (``<name>`` the same node name)."""
    return type(f'Managed{node_class.__name__}', (ManagedMixin, node_class, LifecycleNode),
                {'__doc__': f'{node_class.__name__} as a lifecycle node (ros/lifecycle.py).'})
