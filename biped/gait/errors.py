"""Errors of the gait engine (subclasses of biped's own, so the CLI prints one line)."""

from __future__ import annotations

from biped.errors import ConfigError, InputError

__all__ = ["ModelFileError", "GaitParamError", "GaitPlanError"]


class ModelFileError(ConfigError):
    """A robot model file (MJCF) that biped's parser cannot read or does not support.

    The message names the file, the element and the rule, e.g.
    ``op3.xml: <body name="x">: orientation by 'euler' is not supported; use quat``."""


class GaitParamError(InputError):
    """A gait parameter outside its valid range (names the parameter and the range)."""


class GaitPlanError(InputError):
    """Parameters the planner cannot turn into a balanced walk for this body (a foot
    out of reach, a ZMP that cannot be kept inside the support polygon)."""
