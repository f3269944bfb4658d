"""Passive sway mitigation of crane payloads with pendulum absorbers."""

__version__ = '0.1.0'
