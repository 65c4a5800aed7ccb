"""The errors of the node layer (NodeConfigError: a bad configuration; NodeInputError: a bad message)."""

from __future__ import annotations

from lwl2_ros.core.errors import Lwl2Error


class NodeConfigError(Lwl2Error):
    """A parameter value a node refuses at start-up (the message names the value and the valid range)."""


class NodeInputError(Lwl2Error):
    """A message a node refuses (NaN, wrong array lengths, unknown joint names, ...); the node holds."""
