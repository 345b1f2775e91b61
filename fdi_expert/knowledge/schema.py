"""JSON Schemas of knowledge-base files and expert layers (``fdi-expert kb schema [--expert]``).

The loaders in :mod:`fdi_expert.knowledge.base` are the authority (they also check what a schema
cannot: channels listed under ``channels``, unique ids, weights summing to 1, priors leaving
room for "no fault", an expert layer's new faults complete); the schemas give editors
completion and early checking. Tests check that the shipped files validate against them and
that broken files do not.
"""

from __future__ import annotations

from typing import Any

from ..channels import ESTIMATED, MEASURED
from ..indicators import INDICATORS
from .base import DIRECTIONS, EXPERT_KIND, FAULT_KINDS, KIND, SCHEMA_VERSION

_PROB = {"type": "number", "minimum": 0, "maximum": 1}
_TEXT = {"type": "string", "minLength": 1}
_DATE = {"type": "string", "pattern": r"^\d{4}-\d{2}-\d{2}$",
         "description": "ISO 8601 date, YYYY-MM-DD"}


def _parts() -> dict[str, Any]:
    channel = {"enum": list(ESTIMATED)}
    direction = {"enum": list(DIRECTIONS)}
    expert_prov = {"type": "object", "required": ["source", "author", "date", "reason"],
                   "properties": {"source": {"const": "expert"}, "author": _TEXT, "date": _DATE,
                                  "reason": _TEXT}}
    provenance = {"type": "object", "required": ["source"],
                  "description": "where the entry comes from: source simulated (model, "
                                 "model_sha256, variation) or source expert (author, date, "
                                 "reason)",
                  "properties": {"source": _TEXT, "date": _DATE,
                                 "expert": expert_prov},
                  "if": {"properties": {"source": {"const": "expert"}}},
                  "then": expert_prov}
    symptom = {"type": "object", "additionalProperties": False,
               "required": ["direction", "strength"],
               "properties": {"direction": direction,
                              "strength": {**_PROB, "description": "P(symptom shows | fault)"}}}
    detail = {"type": "object", "properties": {
        "cylinder": {"type": "integer", "minimum": 1, "maximum": 6},
        "direction": direction, "channel": {"enum": list(MEASURED)}, "mode": _TEXT}}
    return {"channel": channel, "direction": direction, "provenance": provenance,
            "symptom": symptom, "detail": detail}


def _variant(p: dict[str, Any], *, complete: bool) -> dict[str, Any]:
    return {"type": "object", "additionalProperties": False,
            "required": ["id", "symptoms", "provenance"] if complete else ["id", "provenance"],
            "properties": {
                "id": _TEXT, "detail": p["detail"],
                "weight": {**_PROB, "description": "share of the fault's prior"},
                "symptoms": {"type": "object", "minProperties": 1 if complete else 0,
                             "propertyNames": p["channel"],
                             "additionalProperties": p["symptom"]},
                "provenance": p["provenance"]}}


def _fault(p: dict[str, Any], *, complete: bool) -> dict[str, Any]:
    return {"type": "object", "additionalProperties": False,
            "required": ["id", "name", "prior", "variants"] if complete else ["id"],
            "properties": {
                "id": _TEXT, "name": _TEXT, "description": {"type": "string"},
                "prior": {**_PROB, "description": "prior probability of the fault"},
                "check_first": {"type": "string", "description": "what to check or do first"},
                "kind": {"enum": list(FAULT_KINDS)},
                "limit": {"type": "object", "additionalProperties": False,
                          "description": "when the fault must be fixed: its indicator "
                                         "reaching value (fdi-expert kb limits)",
                          "required": ["indicator", "value", "provenance"],
                          "properties": {"indicator": {"enum": list(INDICATORS)},
                                         "value": {"type": "number", "exclusiveMinimum": 0},
                                         "provenance": p["provenance"]}},
                "provenance": p["provenance"],
                "variants": {"type": "array", "minItems": 1 if complete else 0,
                             "items": _variant(p, complete=complete)}}}


def _common(p: dict[str, Any]) -> dict[str, Any]:
    candidate = {"type": "object", "additionalProperties": False, "required": ["id", "provenance"],
                 "properties": {"id": _TEXT, "description": {"type": "string"},
                                "provenance": p["provenance"],
                                "symptoms": {"type": "object",
                                             "additionalProperties": p["direction"]}}}
    row = {"type": "object", "description": "P(outcome | hypothesis) for every outcome, "
           "summing to 1", "additionalProperties": _PROB, "minProperties": 2}
    check = {"type": "object", "additionalProperties": False,
             "required": ["id", "name", "procedure", "cost", "outcomes", "likelihoods",
                          "provenance"],
             "properties": {
                 "id": _TEXT, "name": _TEXT, "procedure": _TEXT,
                 "cost": {"type": "object", "additionalProperties": False,
                          "required": ["minutes", "engine_stopped"],
                          "properties": {"minutes": {"type": "number", "exclusiveMinimum": 0},
                                         "engine_stopped": {"type": "boolean"}}},
                 "outcomes": {"type": "array", "minItems": 2, "uniqueItems": True,
                              "items": _TEXT},
                 "likelihoods": {"type": "object", "minProperties": 1,
                                 "description": "keys: a variant id, a fault id, no_fault or "
                                                "default (the most specific applies)",
                                 "additionalProperties": row},
                 "provenance": p["provenance"]}}
    return {
        "checks": {"type": "array", "items": check,
                   "description": "checks the engineer can make, ranked by the diagnosis"},
        "false_alarm": {"type": "object", "propertyNames": {"enum": ["default", *ESTIMATED]},
                        "additionalProperties": {"type": "number", "minimum": 0,
                                                 "maximum": 0.49}},
        "membership": {"type": "object", "additionalProperties": False, "properties": {
            "threshold_z": {"type": "number", "minimum": 0.1, "maximum": 20},
            "slope": {"type": "number", "minimum": 0.1, "maximum": 50}}},
        "candidate_sensors": {"type": "array", "items": candidate},
        "network": {"type": "object", "additionalProperties": False, "properties": {
            "max_faults": {"type": "integer", "minimum": 1, "maximum": 2,
                           "description": "engine faults the network holds at once (1: one "
                                          "at a time, the default; 2: pairs too)"},
            "mismatch_prior": {"type": "number", "minimum": 0, "maximum": 0.5,
                               "description": "prior probability that no hypothesis describes "
                                              "the readings (0.001 by default; 0: off)"}}},
    }


def kb_json_schema() -> dict[str, Any]:
    """The schema of a built knowledge base (``kind: fdi-expert-knowledge-base``)."""
    p = _parts()
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://fdi-expert.invalid/schema/knowledge-base-v1.json",
        "title": "fdi-expert knowledge base",
        "type": "object", "additionalProperties": False,
        "required": ["schema_version", "kind", "channels", "faults"],
        "properties": {
            "schema_version": {"const": SCHEMA_VERSION},
            "kind": {"const": KIND},
            "name": _TEXT, "description": {"type": "string"},
            "channels": {"type": "array", "minItems": 1, "uniqueItems": True,
                         "items": p["channel"]},
            **_common(p),
            "faults": {"type": "array", "minItems": 1, "items": _fault(p, complete=True)},
            "provenance": {"type": "object"},
        },
    }


def expert_json_schema() -> dict[str, Any]:
    """The schema of an expert layer (``kind: fdi-expert-knowledge-expert``): what knowledge
    editors write. An entry with a known id changes only the fields it gives; a new fault needs
    name, prior and variants (the loader checks which ids are new)."""
    p = _parts()
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://fdi-expert.invalid/schema/expert-layer-v1.json",
        "title": "fdi-expert expert layer",
        "type": "object", "additionalProperties": False,
        "required": ["schema_version", "kind"],
        "properties": {
            "schema_version": {"const": SCHEMA_VERSION},
            "kind": {"const": EXPERT_KIND},
            "description": {"type": "string"},
            **_common(p),
            "faults": {"type": "array", "items": _fault(p, complete=False)},
        },
    }
