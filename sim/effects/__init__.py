"""Pluggable physics effects (diagnosis.md vocabulary), all sharing :class:`sim.effects.base.Effect`.

This module is the registry: a new effect is one module in ``sim/effects/`` (a subclass of
``Effect`` overriding the hooks it needs) plus its import and its entry in ``EFFECTS`` below.
``EFFECTS`` maps each id to its class; :func:`make_effect` builds one from
named parameters and raises :class:`sim.exceptions.ParameterError` on an
unknown id, an unknown parameter or a value out of bounds.
"""

from __future__ import annotations

from sim.effects.base import HOOKS, Effect, ModelSpec, ParameterSpec, TrackSpec
from sim.effects.surface import ContactPlasticity, LateralWheelSpread, RailGeometryWear, SurfaceIrregularity
from sim.effects.track_support import HangingSleeper, RailPadDegradation
from sim.effects.wheelset import WheelsetFlexibility
from sim.exceptions import ParameterError

EFFECTS: dict[str, type[Effect]] = {
    cls.id: cls
    for cls in (
        RailGeometryWear,
        HangingSleeper,
        RailPadDegradation,
        WheelsetFlexibility,
        SurfaceIrregularity,
        LateralWheelSpread,
        ContactPlasticity,
    )
}

__all__ = ["EFFECTS", "HOOKS", "Effect", "ModelSpec", "ParameterSpec", "TrackSpec", "make_effect"]


def make_effect(effect_id: str, **params) -> Effect:
    try:
        cls = EFFECTS[effect_id]
    except KeyError:
        raise ParameterError(f"unknown effect {effect_id!r}; known: {', '.join(EFFECTS)}") from None
    return cls(**params)
