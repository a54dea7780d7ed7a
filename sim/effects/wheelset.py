"""Wheelset flexibility: a modal bending DOF between the axle and the contact (seed 002 section 5)."""

from __future__ import annotations

from sim.effects.base import Effect, ModelSpec, ParameterSpec


class WheelsetFlexibility(Effect):
    id = "wheelset_flexibility"
    description = ("wheelset bending mode coupled to the contact: a modal mass (modal_mass_ratio of the wheel "
                   "mass) carries the contact and is joined to the rigid axle by a spring-damper tuned to "
                   "frequency_hz and damping_ratio (seed 002 section 5: asymmetric bending, resonance ~115 Hz). "
                   "frequency_hz is an input: its default is seed 002's result, which gives no wheel or axle "
                   "masses or axle bending stiffness to derive it from")
    PARAMETERS = (
        ParameterSpec("frequency_hz", 115.0, (40.0, 400.0), "Hz", "bending mode frequency with the axle held"),
        ParameterSpec("damping_ratio", 0.02, (0.0, 0.5), "1", "modal damping ratio"),
        ParameterSpec("modal_mass_ratio", 0.3, (0.05, 0.9), "1", "share of the wheel mass moving with the mode at the contact"),
    )

    def apply(self, model: ModelSpec) -> None:
        model.wheelset_flexibility = dict(self.params)
