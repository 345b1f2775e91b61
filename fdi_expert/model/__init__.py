"""The physical model of the paper (eq. 1-14), identification and simulation."""

from __future__ import annotations

from pathlib import Path

from ..resources import shipped
from .engine import EngineModel, outputs_to_channels
from .equations import HEALTHY, Constants, Outputs, Pipe, Variation, evaluate
from .modelfile import ModelFile, NoiseStats, load_model

DEFAULT_MODEL = "models/reference-engine.yaml"


def default_model_path() -> Path:
    """Path of the shipped reference engine."""
    return shipped(DEFAULT_MODEL)


def load_default_model() -> EngineModel:
    """The shipped reference engine, ready to evaluate."""
    return EngineModel(load_model(default_model_path()))


def load_engine(path: str | Path | None = None) -> EngineModel:
    """A model file (the shipped reference engine when ``path`` is None)."""
    return EngineModel(load_model(path if path is not None else default_model_path()))


__all__ = ["HEALTHY", "Constants", "DEFAULT_MODEL", "EngineModel", "ModelFile", "NoiseStats",
           "Outputs", "Pipe", "Variation", "default_model_path", "evaluate", "load_default_model",
           "load_engine", "load_model", "outputs_to_channels"]
