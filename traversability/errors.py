"""Errors the user can act on: each message names the file or config key at fault."""


class InputError(ValueError):
    """Bad input data (a heightmap, a trajectory, a checkpoint); the message names the file."""


class ConfigError(ValueError):
    """Bad configuration; the message names the config key."""
