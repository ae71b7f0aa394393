"""Spec parsing: YAML → validated, frozen dataclasses (errors carry file, key path and line)."""
from .parse import BASE, load_spec, parse_spec, parse_spec_data
from .schema import Spec

__all__ = ["BASE", "Spec", "load_spec", "parse_spec", "parse_spec_data"]
