"""The one catalogue of fault kinds: what each changes, its variants, units, drawing.

Every layer that needs to know what a fault *is* reads it here and nowhere else: the model
applies its parameter variation (the paper's eq. 15-22), the signature table and the knowledge
base builder list its variants, a scenario or a knowledge base validates its details, the
campaign's engines of other physics apply it to their own quantities, the plots draw it. Adding
a fault kind is one :class:`FaultKind` entry here and its knowledge-base text in the expert
layer (``knowledge/expert.yaml``: name, prior, checks).

A kind's effects are *multipliers*, each 1.0 when healthy: ``variation`` gives those of the
paper's model (fields of :class:`~fdi_expert.model.equations.Variation`), ``physics`` those of
the campaign's engines of other physics (fields of :class:`~fdi_expert.evaluate.physics.Faults`),
``readings`` those of sensor readings themselves (a power sensor reading low). Several faults at
once multiply their multipliers, field by field.

>>> [k.id for k in CATALOGUE.kinds if k.diagnosable]
['F1', 'F2', 'F3', 'F4', 'F5', 'F6']
>>> CATALOGUE["F3"].name, CATALOGUE["F3"].parameter
('clogged fuel filter', 'D_c1')
>>> CATALOGUE.variant_id(FaultSpec("F1", cylinder=2, direction="increase"))
'F1.cyl2.increase'
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

N_CYL = 6
DIRECTIONS: tuple[str, ...] = ("increase", "decrease")
F2_MODES: tuple[str, ...] = ("viscosity_up", "viscosity_down", "density_up", "density_down",
                             "lhv_down")
DETAIL_KEYS: tuple[str, ...] = ("cylinder", "direction", "mode")
"""The detail keys a variant may carry (the fields of :class:`FaultSpec`)."""

Multipliers = dict[str, Any]
"""Field -> multiplier (a scalar, or an array over time; ``m_fi`` has a last axis of 6)."""


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """One fault hypothesis: a kind and, for kinds with variants, its detail (F1 a cylinder
    and a direction, F2 a mode)."""

    fault: str
    cylinder: int | None = None
    direction: str | None = None
    mode: str | None = None

    def detail(self) -> dict[str, Any]:
        """The detail keys the kind declares, with this spec's values ({} for F3-F6)."""
        kind = CATALOGUE.get(self.fault)
        keys = kind.detail_keys if kind is not None else ()
        return {k: getattr(self, k) for k in keys}


def _sign(spec: FaultSpec) -> float:
    return 1.0 if spec.direction == "increase" else -1.0


def _cylinder_factor(s: np.ndarray, spec: FaultSpec) -> np.ndarray:
    m = np.ones(np.shape(s) + (N_CYL,))
    m[..., (spec.cylinder or 1) - 1] = 1.0 + _sign(spec) * s
    return m


_F2_FIELD = {"viscosity_up": ("mu", 1.0), "viscosity_down": ("mu", -1.0),
             "density_up": ("rho", 1.0), "density_down": ("rho", -1.0),
             "lhv_down": ("LHV", -1.0)}
_F2_SYMBOL = {"mu": "μ_c", "rho": "ρ_c", "LHV": "LHV"}
_F2_UNIT = {"mu": "fraction of the fuel's viscosity", "rho": "fraction of the fuel's density",
            "LHV": "fraction of the fuel's heating value"}


def _f2_variation(s: np.ndarray, spec: FaultSpec, coupling: float) -> Multipliers:
    key, sign = _F2_FIELD[spec.mode or ""]
    if key == "LHV":                                             # eq. (19), (20)
        return {"LHV": 1.0 - s, "omega": 1.0 - s * coupling}
    return {f"{key}_c": 1.0 + sign * s}                          # eq. (18)


def _f2_describe(spec: FaultSpec) -> str:
    key, sign = _F2_FIELD[spec.mode or ""]
    text = f"{_F2_SYMBOL[key]} {'+' if sign > 0 else '-'}1 %"
    return text + (", ω -1 %" if key == "LHV" else "")


def _fuel_loss(s: np.ndarray, spec: FaultSpec, coupling: float) -> Multipliers:
    return {"m_f": 1.0 - s, "D_carb": 1.0 - s}                   # eq. (22)


@dataclass(frozen=True, slots=True)
class FaultKind:
    """One kind of fault (or, with ``diagnosable`` False, a perturbation the campaign injects
    that no hypothesis of the knowledge base stands for).

    ``variants`` lists every sub-hypothesis (one spec without detail for a kind without
    variants); ``choices`` the allowed values of each detail key; ``variation(s, spec,
    speed_coupling)`` the model's multipliers at severity ``s`` (a fraction; ``speed_coupling``
    scales the speed change eq. 17 and 20 attach to F1 and F2/LHV); ``describe(spec)`` the
    paper's 1 % variation as text; ``physics(s, spec)`` the multipliers of the campaign's
    engines of other physics; ``readings(s, spec)`` multipliers of the readings themselves.
    """

    id: str
    name: str
    equation: str
    parameter: str
    severity_unit: str
    variants: tuple[FaultSpec, ...]
    choices: Mapping[str, tuple[Any, ...]]
    variation: Callable[[np.ndarray, FaultSpec, float], Multipliers] | None
    describe: Callable[[FaultSpec], str]
    physics: Callable[[np.ndarray, FaultSpec], Multipliers] | None
    colour: str
    line: str = "-"
    readings: Callable[[np.ndarray, FaultSpec], Multipliers] | None = None
    diagnosable: bool = True
    unit_of: Callable[[FaultSpec], str] | None = None

    @property
    def detail_keys(self) -> tuple[str, ...]:
        return tuple(self.choices)

    def severity_unit_of(self, spec: FaultSpec) -> str:
        """What a severity of this variant measures (F2's depends on the mode)."""
        return self.unit_of(spec) if self.unit_of is not None else self.severity_unit

    def check(self, spec: FaultSpec) -> str | None:
        """Why ``spec`` is not a valid variant of this kind (None when it is)."""
        for key, allowed in self.choices.items():
            value = getattr(spec, key)
            if value not in allowed:
                if all(isinstance(a, int) for a in allowed):
                    return f"{self.id} needs '{key}' {min(allowed)}..{max(allowed)}"
                return f"{self.id} needs '{key}', one of {', '.join(map(str, allowed))}"
        for key in DETAIL_KEYS:
            if key not in self.choices and getattr(spec, key) is not None:
                return f"{self.id} takes no '{key}'"
        return None

    def variant_id(self, spec: FaultSpec) -> str:
        """The knowledge-base id of a variant: F1.cyl2.increase, F2.viscosity_up, F3."""
        parts = [self.id]
        for key in self.choices:
            value = getattr(spec, key)
            parts.append(f"cyl{value}" if key == "cylinder" else str(value))
        return ".".join(parts)


@dataclass(frozen=True, slots=True)
class Catalogue:
    """The fault kinds, in order; looked up by id. Immutable: a catalogue with another kind is
    ``CATALOGUE.with_kind(kind)``."""

    kinds: tuple[FaultKind, ...]
    _by_id: Mapping[str, FaultKind] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_id = {k.id: k for k in self.kinds}
        if len(by_id) != len(self.kinds):
            raise ValueError("fault catalogue: duplicate kind ids")
        object.__setattr__(self, "_by_id", MappingProxyType(by_id))

    def __getitem__(self, fault: str) -> FaultKind:
        return self._by_id[fault]

    def __contains__(self, fault: object) -> bool:
        return fault in self._by_id

    def __iter__(self) -> Iterator[FaultKind]:
        return iter(self.kinds)

    def get(self, fault: str) -> FaultKind | None:
        return self._by_id.get(fault)

    def with_kind(self, kind: FaultKind) -> Catalogue:
        """This catalogue and one kind more (or one replaced, by id)."""
        return Catalogue(tuple(k for k in self.kinds if k.id != kind.id) + (kind,))

    @property
    def diagnosable(self) -> tuple[FaultKind, ...]:
        return tuple(k for k in self.kinds if k.diagnosable)

    def names(self) -> dict[str, str]:
        """Id -> name of the kinds a knowledge base ranks."""
        return {k.id: k.name for k in self.diagnosable}

    def variants(self) -> list[FaultSpec]:
        """Every sub-hypothesis of the diagnosable kinds, in a fixed order."""
        return [v for k in self.diagnosable for v in k.variants]

    def check(self, spec: FaultSpec, *, diagnosable: bool = True) -> str | None:
        """Why a spec is not a valid fault (None when it is)."""
        kind = self.get(spec.fault)
        if kind is None or (diagnosable and not kind.diagnosable):
            known = [k.id for k in (self.diagnosable if diagnosable else self.kinds)]
            return f"unknown fault '{spec.fault}'; expected one of {', '.join(known)}"
        return kind.check(spec)

    def variant_id(self, spec: FaultSpec) -> str:
        return self[spec.fault].variant_id(spec)

    def describe(self, spec: FaultSpec) -> str:
        return self[spec.fault].describe(spec)


def _kind_without_variants(id: str, *, name: str, equation: str, parameter: str,
                           severity_unit: str, variation: Callable[..., Multipliers],
                           describe: str, physics: Callable[..., Multipliers], colour: str,
                           line: str) -> FaultKind:
    return FaultKind(id, name, equation, parameter, severity_unit, (FaultSpec(id),), {},
                     variation, lambda spec: describe, physics, colour, line)


CATALOGUE = Catalogue((
    FaultKind(
        "F1", "faulty injector", "eq. (15), (17)", "m_fi",
        "fraction of the cylinder's fuel (+ more, - less)",
        tuple(FaultSpec("F1", cylinder=k, direction=d) for k in range(1, N_CYL + 1)
              for d in DIRECTIONS),
        {"cylinder": tuple(range(1, N_CYL + 1)), "direction": DIRECTIONS},
        lambda s, spec, c: {"m_fi": _cylinder_factor(s, spec), "omega": 1.0 + _sign(spec) * s * c},
        lambda spec: (f"m_f{spec.cylinder} {'+' if _sign(spec) > 0 else '-'}1 %, "
                      f"ω {'+' if _sign(spec) > 0 else '-'}1 %"),
        lambda s, spec: {"m_fi": _cylinder_factor(s, spec)},
        "#d62728",
        unit_of=lambda spec: ("fraction of the cylinder's fuel (+ more, - less)"
                              if spec.direction is None else
                              f"fraction of the cylinder's fuel "
                              f"({'more' if spec.direction == 'increase' else 'less'})")),
    FaultKind(
        "F2", "fuel contamination", "eq. (18)-(20)", "μ_c, ρ_c, LHV",
        "fraction of the fuel's property",
        tuple(FaultSpec("F2", mode=m) for m in F2_MODES), {"mode": F2_MODES},
        _f2_variation, _f2_describe,
        lambda s, spec: {_F2_FIELD[spec.mode or ""][0]:
                         1.0 + _F2_FIELD[spec.mode or ""][1] * s},
        "#9467bd", unit_of=lambda spec: _F2_UNIT[_F2_FIELD[spec.mode or ""][0]]),
    _kind_without_variants(
        "F3", name="clogged fuel filter", equation="eq. (21)", parameter="D_c1",
        severity_unit="fraction of the filter's flow diameter lost",
        variation=lambda s, spec, c: {"D_c1": 1.0 - s}, describe="D_c1 -1 %",
        physics=lambda s, spec: {"D_filter": 1.0 - s}, colour="#ff7f0e", line="-"),
    _kind_without_variants(
        "F4", name="defective lift pump", equation="eq. (22)", parameter="m_f, D_carb",
        severity_unit="fraction of the fuel delivery lost", variation=_fuel_loss,
        describe="m_f -1 %, D_carb -1 %",
        physics=lambda s, spec: {"m_f": 1.0 - s, "disp": 1.0 - s}, colour="#2ca02c",
        line="--"),
    _kind_without_variants(
        "F5", name="defective injection pump", equation="eq. (22)", parameter="m_f, D_carb",
        severity_unit="fraction of the fuel delivery lost", variation=_fuel_loss,
        describe="m_f -1 %, D_carb -1 %",
        physics=lambda s, spec: {"m_f": 1.0 - s, "disp": 1.0 - s}, colour="#1f77b4",
        line=":"),
    _kind_without_variants(
        "F6", name="fuel leak", equation="eq. (22)", parameter="m_f, D_carb",
        severity_unit="fraction of the fuel flow leaked", variation=_fuel_loss,
        describe="m_f -1 %, D_carb -1 %",
        physics=lambda s, spec: {"m_f": 1.0 - s, "disp": 1.0 - s}, colour="#8c564b",
        line="-."),
    FaultKind(
        "P", "power reading low", "-", "power sensor", "fraction of the power reading lost",
        (FaultSpec("P"),), {}, None, lambda spec: "Po reading -1 %", None, "#7f7f7f",
        readings=lambda s, spec: {"engine_power": 1.0 - s}, diagnosable=False),
))
"""The paper's six faults, and ``P``: a power reading low by the severity with nothing else
changed, a symptom no fault explains (campaigns only: no hypothesis stands for it)."""


def apply(effect: str, load: list[tuple[FaultSpec, Any]] | tuple[tuple[FaultSpec, Any], ...], *,
          catalogue: Catalogue = CATALOGUE, speed_coupling: float = 1.0) -> Multipliers:
    """The product of the multipliers of several (spec, severity) pairs for one effect
    (``"variation"``, ``"physics"`` or ``"readings"``); fields no fault touches are absent.

    >>> m = apply("variation", [(FaultSpec("F3"), 0.1), (FaultSpec("F6"), 0.05)])
    >>> {k: round(float(v), 3) for k, v in sorted(m.items())}
    {'D_c1': 0.9, 'D_carb': 0.95, 'm_f': 0.95}
    """
    out: Multipliers = {}
    for spec, sev in load:
        fn = getattr(catalogue[spec.fault], effect)
        if fn is None:
            continue
        s = np.asarray(sev, dtype=float)
        parts = fn(s, spec, speed_coupling) if effect == "variation" else fn(s, spec)
        for k, v in parts.items():
            out[k] = out[k] * v if k in out else v
    return out
