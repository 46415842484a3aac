"""One exception base for the package; every error a user can cause derives from it."""

from __future__ import annotations


class SurenaError(Exception):
    """Base of every error raised on purpose by surena-sim."""


class ScenarioError(SurenaError):
    """A scenario file or override is invalid. The message names the file, the key and the problem."""


class ControllerError(SurenaError):
    """A controller cannot be found, built or run."""


class ModelError(SurenaError):
    """A model file is missing or does not have the structure the package relies on."""


class SolverError(SurenaError):
    """A QP solve failed in a way the caller must handle."""
