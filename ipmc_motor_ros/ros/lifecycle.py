"""The nodes' lifecycle, written once: a node is built by its transitions.

A :class:`ManagedNode` is an rclpy ``LifecycleNode`` whose subclass says what configure
builds (``_build``), what activate and deactivate do (``set_active``) and what cleanup
drops (``_teardown``). The two executables of a node are this one class:

* the managed executable (``sim_lifecycle_node``) constructs it ``autostart=False``: it
  starts *unconfigured*, with the standard ``lifecycle_msgs`` services (``~/change_state``,
  ``~/get_state``, ...), and a lifecycle manager brings it up;
* the plain executable (``sim_node``) constructs it ``autostart=True``: it configures and
  activates itself in the constructor, without those services (rcl still creates its
  ``~/transition_event`` topic), and a build that fails raises its StartupError (one
  line, exit 2).

The transitions:

* configure: ``_build()``: parameters declared and read, the model loaded, topics,
  services and timers created, inactive (a build that fails: FAILURE, logged);
* activate / deactivate: ``set_active(True / False)`` (the sim runs physics and publishes,
  or neither; the driver drives, or publishes 0 V once and then nothing);
* cleanup and shutdown: every publisher, subscription, service, client and timer the node
  created since configure began (by the build, or at run time, as a timer for a new rate)
  is destroyed, then ``_teardown()``. The parameters stay declared (they are the node's:
  set them while unconfigured and the next configure reads them; one still at the default
  it was declared with takes the default of the model configured next).

Diagnostics follow the topics: 1 Hz while active, nothing while inactive or unconfigured.
"""

from __future__ import annotations

from typing import Any

from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn

from .runtime import watch_of


class ManagedNode(LifecycleNode):
    """A lifecycle node over ``_build`` / ``set_active`` / ``_teardown``.

    What it creates while configured (``create_publisher`` and the rest) it records, in
    order, and destroys at cleanup; what rclpy creates with the node (its parameter
    services) is not the build's and stays.
    """

    def __init__(self, node_name: str, *, autostart: bool = True, **kwargs: Any) -> None:
        self._owned: list[tuple[str, Any]] = []     # (kind, entity) made while configured
        self._recording = False
        self._made = False                          # configured (built)
        self._active = False
        self._build_error: BaseException | None = None
        self._autostart = autostart
        super().__init__(node_name, enable_communication_interface=not autostart, **kwargs)
        watch_of(self)                              # its start mark, before the build
        if autostart:
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise self._build_error or RuntimeError(f'{node_name}: configure failed')
            self.trigger_activate()

    # ------------------------------------------------------------------ to override
    def _build(self) -> None:
        """Declare, load and create what the node needs; inactive."""
        raise NotImplementedError

    def set_active(self, active: bool) -> None:
        """Start (True) or stop (False) what the node does."""
        raise NotImplementedError

    def _teardown(self) -> None:
        """Drop what the build holds beyond its entities (the model, a server)."""

    # ------------------------------------------------------------------ transitions
    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Build the node, inactive."""
        self._active = False            # built inactive: nothing advertised to publish yet
        self._recording = True
        try:
            self._build()
        except Exception as exc:  # noqa: BLE001  (a build that fails is a FAILURE)
            self._build_error = exc
            if not self._autostart:      # (self-started: the caller says it, in one line)
                self.get_logger().error(f'configure failed: {type(exc).__name__}: {exc}')
            self._release()
            return TransitionCallbackReturn.FAILURE
        self._made = True
        self._active = False
        if not self._autostart:
            self.get_logger().info('configured (inactive)')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        """Start it."""
        self.set_active(True)
        if not self._autostart:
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
        if self._made:
            if self._active:
                self.set_active(False)
            self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_exit(self) -> None:
        """At process exit (``spin_node``): deactivate what is active (the driver: 0 V)."""
        if self._made and self._active:
            self.set_active(False)

    # ------------------------------------------------------------------ entities
    def _own(self, kind: str, entity: Any) -> Any:
        if self._recording:
            self._owned.append((kind, entity))
        return entity

    def create_publisher(self, *args: Any, **kwargs: Any) -> Any:
        """Create a publisher (destroyed at cleanup when made while configured)."""
        return self._own('publisher', super().create_publisher(*args, **kwargs))

    def create_subscription(self, *args: Any, **kwargs: Any) -> Any:
        """Create a subscription (destroyed at cleanup when made while configured)."""
        return self._own('subscription', super().create_subscription(*args, **kwargs))

    def create_service(self, *args: Any, **kwargs: Any) -> Any:
        """Create a service (destroyed at cleanup when made while configured)."""
        return self._own('service', super().create_service(*args, **kwargs))

    def create_client(self, *args: Any, **kwargs: Any) -> Any:
        """Create a client (destroyed at cleanup when made while configured)."""
        return self._own('client', super().create_client(*args, **kwargs))

    def create_timer(self, *args: Any, **kwargs: Any) -> Any:
        """Create a timer (destroyed at cleanup when made while configured)."""
        return self._own('timer', super().create_timer(*args, **kwargs))

    def _release(self) -> None:
        """Destroy every entity made since configure began, newest first; drop the build."""
        self._teardown()
        destroy = {'timer': self.destroy_timer, 'subscription': self.destroy_subscription,
                   'service': self.destroy_service, 'client': self.destroy_client,
                   'publisher': self.destroy_publisher}
        for kind, entity in reversed(self._owned):
            destroy[kind](entity)           # (one destroyed already: rclpy ignores it)
        self._owned.clear()
        self._recording = False
        for remove, cb in ((self.remove_on_set_parameters_callback, '_on_set_parameters'),
                           (self.remove_post_set_parameters_callback, '_after_set_parameters')):
            try:
                remove(getattr(self, cb))
            except (ValueError, AttributeError):   # not added: the build failed before it
                pass
        self._made = False
        self._active = False
