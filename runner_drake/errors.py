"""The one error type for bad input: a configuration, model file or option
that cannot take effect. The command line turns it into exit code 2."""


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type, out of range or
    inconsistent with another; the message names the field."""
