"""fdi-expert: a diagnostic expert system for the fuel injection system of marine Diesel engines.

The data flows one way: model -> signatures -> knowledge base -> compiled rules and network ->
diagnosis. ``import fdi_expert`` stays light: numpy and yaml, never pgmpy, scikit-learn
or matplotlib.

>>> from fdi_expert import load_diagnoser
>>> dx = load_diagnoser()
>>> dx.diagnose({"engine_speed": 1500.0}).status       # no rack: no residual can be formed
'indeterminate'
"""

from __future__ import annotations

from .diagnosis import Diagnoser, Diagnosis, RankedFault, load_diagnoser
from .errors import FdiError, InputError, KnowledgeBaseError, ModelError, ScenarioError
from .knowledge.base import KnowledgeBase, load_kb
from .model import EngineModel, load_default_model, load_engine
from .monitor import Episode, Monitor, MonitorResult, MonitorSettings

__version__ = "0.2.0"

__all__ = [
    "Diagnoser",
    "Diagnosis",
    "EngineModel",
    "Episode",
    "FdiError",
    "InputError",
    "KnowledgeBase",
    "KnowledgeBaseError",
    "ModelError",
    "Monitor",
    "MonitorResult",
    "MonitorSettings",
    "RankedFault",
    "ScenarioError",
    "__version__",
    "load_default_model",
    "load_diagnoser",
    "load_engine",
    "load_kb",
]
