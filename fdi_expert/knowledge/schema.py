"""JSON Schema of the knowledge base file (``fdi-expert kb schema``), for editors.

The loader in :mod:`fdi_expert.knowledge.base` is the authority (it also checks what a schema
cannot: channels listed under ``channels``, unique ids, weights summing to 1, priors leaving
room for "no fault"); the schema gives editors completion and early checking. A test checks
that the shipped knowledge base validates against it and that broken files do not.
"""

from __future__ import annotations

from ..channels import ESTIMATED
from .base import KIND, SCHEMA_VERSION

_PROB = {"type": "number", "minimum": 0, "maximum": 1}
_TEXT = {"type": "string"}


def kb_json_schema() -> dict:
    channel = {"enum": list(ESTIMATED)}
    direction = {"enum": ["increase", "decrease"]}
    symptom = {"type": "object", "additionalProperties": False,
               "required": ["direction", "strength"],
               "properties": {"direction": direction,
                              "strength": {**_PROB, "description": "P(symptom shows | fault)"}}}
    provenance = {"type": "object", "description": "simulated: model, model_sha256, variation; "
                  "expert: author, date, reason"}
    variant = {"type": "object", "additionalProperties": False, "required": ["id", "symptoms"],
               "properties": {
                   "id": _TEXT, "detail": {"type": "object"},
                   "weight": {**_PROB, "description": "share of the fault's prior"},
                   "symptoms": {"type": "object", "minProperties": 1,
                                "propertyNames": channel,
                                "additionalProperties": symptom},
                   "provenance": provenance}}
    fault = {"type": "object", "additionalProperties": False,
             "required": ["id", "name", "prior", "variants"],
             "properties": {
                 "id": _TEXT, "name": _TEXT, "description": _TEXT,
                 "prior": {**_PROB, "description": "prior probability of the fault"},
                 "check_first": {**_TEXT, "description": "what to check or do first"},
                 "kind": {"enum": ["engine", "sensor"]},
                 "variants": {"type": "array", "minItems": 1, "items": variant}}}
    candidate = {"type": "object", "additionalProperties": False, "required": ["id"],
                 "properties": {"id": _TEXT, "description": _TEXT, "provenance": provenance,
                                "symptoms": {"type": "object", "additionalProperties": direction}}}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://fdi-expert.invalid/schema/knowledge-base-v1.json",
        "title": "fdi-expert knowledge base",
        "type": "object", "additionalProperties": False,
        "required": ["schema_version", "kind", "channels", "faults"],
        "properties": {
            "schema_version": {"const": SCHEMA_VERSION},
            "kind": {"const": KIND},
            "name": _TEXT, "description": _TEXT,
            "channels": {"type": "array", "minItems": 1, "uniqueItems": True, "items": channel},
            "false_alarm": {"type": "object", "propertyNames": {"enum": ["default", *ESTIMATED]},
                            "additionalProperties": {"type": "number", "minimum": 0,
                                                     "exclusiveMaximum": 0.5}},
            "membership": {"type": "object", "additionalProperties": False, "properties": {
                "threshold_z": {"type": "number", "minimum": 0.1, "maximum": 20},
                "slope": {"type": "number", "minimum": 0.1, "maximum": 50}}},
            "faults": {"type": "array", "minItems": 1, "items": fault},
            "candidate_sensors": {"type": "array", "items": candidate},
            "provenance": provenance,
        },
    }
