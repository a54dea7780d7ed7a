"""Wheelset flexibility: a modal bending DOF between the axle and the contact (seed 002 section 5)."""

from __future__ import annotations

import math

import numpy as np

from sim.effects.base import Effect, ParameterSpec
from sim.exceptions import ParameterError
from sim.vehicle import GRAVITY_M_PER_S2, VehicleModel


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

    def apply_vehicle(self, vehicle: VehicleModel) -> None:
        """Split the leading wheel: the contact sits on a modal mass joined to the rigid axle."""
        axle = vehicle.wheel_dofs[0]
        if vehicle.axlebox_dofs[0] != axle:
            # a second split would hang a mode on the first one's modal mass: not the wheelset's bending
            raise ParameterError("wheelset_flexibility is given twice; give it once")
        m_w = vehicle.mass[axle, axle]
        m_mode = self.params["modal_mass_ratio"] * m_w
        vehicle.mass[axle, axle] = m_w - m_mode
        vehicle.gravity_force_N[axle] = -(m_w - m_mode) * GRAVITY_M_PER_S2
        dof = vehicle.add_dof(vehicle.dof_names[axle].replace(".z", ".bending"), m_mode)
        k = m_mode * (2 * np.pi * self.params["frequency_hz"]) ** 2
        c = 2 * self.params["damping_ratio"] * math.sqrt(k * m_mode)
        vehicle.add_spring(dof, axle, k, c)
        vehicle.wheel_dofs[0] = dof   # the contact acts on the modal mass
        vehicle.axlebox_dofs[0] = axle  # the axle box reads the rigid part
