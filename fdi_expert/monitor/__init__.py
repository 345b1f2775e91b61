"""Diagnosis over time (see :mod:`fdi_expert.monitor.core`): a stateful, causal monitor that a
supervision program feeds sample by sample, or that runs over a whole series."""

from __future__ import annotations

from .context import monitor_slopes
from .core import Monitor
from .result import Episode, MonitorResult, StatusChange
from .settings import MonitorSettings
from .state import STATE_VERSION, MonitorState

__all__ = ["STATE_VERSION", "Episode", "Monitor", "MonitorResult", "MonitorSettings",
           "MonitorState", "StatusChange", "monitor_slopes"]
