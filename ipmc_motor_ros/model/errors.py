"""Small error classes of the model layer (one module, as in rosbags)."""


class ModelError(Exception):
    """Base class of every error the model layer raises on purpose."""


class ConfigError(ModelError, ValueError):
    """A configuration value is missing, of the wrong type or out of its allowed range."""


class StartInsideRotorError(ConfigError):
    """At its initial angle the rotor overlaps the straight strips (``penetration_m``)."""

    def __init__(self, message: str, penetration_m: float):
        super().__init__(message)
        self.penetration_m = penetration_m


class SimulationError(ModelError, RuntimeError):
    """The simulation was asked to do something it cannot (bad input, diverged state)."""


class CacheError(ModelError):
    """A cached reduced model is unreadable or does not match what was asked for."""
