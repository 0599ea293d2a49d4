"""Small error classes of the model layer (one module, as in rosbags)."""


class ModelError(Exception):
    """Base class of every error the model layer raises on purpose."""


#: The longest excerpt of a value an error text quotes.
EXCERPT_CHARS = 120


def excerpt(value: object, limit: int = EXCERPT_CHARS) -> str:
    """Return a short ``repr`` of ``value`` (an error never quotes a whole value).

    ``reprlib`` bounds the depth and the items shown before anything is formatted, so a
    huge or deeply nested value (a YAML alias bomb) costs no more than its excerpt.
    """
    import reprlib
    r = reprlib.Repr()               # (Python 3.11: attributes, not constructor arguments)
    r.maxlevel = 3
    r.maxtuple = r.maxlist = r.maxarray = r.maxdict = r.maxset = r.maxfrozenset = 6
    r.maxdeque = 6
    r.maxstring = r.maxother = limit
    r.maxlong = 40
    text = r.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + '...'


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
