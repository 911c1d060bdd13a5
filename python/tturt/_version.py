"""The one version source (pyproject.toml reads it; tturt.__version__ re-exports it)."""
__version__ = "0.4.0"
