"""Settings files: the TOML reader, its error and the tables that the
paper's configuration files and the users' task files share."""

from .toml import ConfigError, DSConfig, read_toml

__all__ = ["ConfigError", "DSConfig", "read_toml"]
