"""One simulation case: options -> model (parameters + effects) -> solver -> outputs.

Public API: :class:`SimulationOptions`, :func:`simulate`, :class:`SimulationResult`
(``to_dict()`` is the ``shm simulate --json`` document), and
:func:`simulate_train_passage` (the sensor signal of a whole train at 10 kHz).

Defaults: the designed 1:9 54E1 crossing, facing, 140 km/h, the VIRM-like
*car* (four wheelsets, half-vehicle pitch-plane model) on the rail-beam
track with parameter set ``Wei2020_VIRM_54E1``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sim.effects import EFFECTS, ModelSpec, make_effect
from sim.exceptions import ParameterError
from sim.outputs import SimulationResult, wheel_outputs
from sim.parameters import RAIL_SECTIONS, get_parameters
from sim.solver import ExplicitSupport, HHTSolver
from sim.solver.assembly import assemble
from sim.track import build_moving_track, build_rail_beam
from sim.track.rail_beam import static_rail_deflection_m
from sim.vehicle import GRAVITY_M_PER_S2, VEHICLE_LEVELS, build_vehicle

DIRECTIONS = ("facing", "trailing")
TRACKS = ("rail_beam", "moving")
# values a set may give for a whole sleeper under both rails (``rails_per_sleeper``)
SHARED_SLEEPER_KEYS = ("sleeper_mass_kg", "ballast_stiffness_N_per_m", "ballast_damping_Ns_per_m")

__all__ = ["SimulationOptions", "SimulationResult", "simulate", "simulate_train_passage", "build_case"]


@dataclass
class SimulationOptions:
    """Everything that defines one case (units in the names; see docs/dynamics.md).

    ``effects``: list of ``(id, {param: value})``. ``wheels``: number of wheels
    of a Monte Carlo over the lateral spread (1: one wheel at ``lateral_mm``).
    ``x_window_m``: the leading wheel's path, always given as (min, max); a
    facing move runs it upwards, a trailing move downwards.
    """

    angle: str = "1:9"
    rail: str = "54E1"
    direction: str = "facing"
    speed_kmh: float = 140.0
    profiles: Any = None
    lateral_mm: float = 0.0
    effects: list = field(default_factory=list)
    wheels: int = 1
    seed: int = 0
    parameters: str = "Wei2020_VIRM_54E1"
    track: str = "rail_beam"
    vehicle: str = "car"
    load_factor: float = 1.0
    x_window_m: tuple[float, float] = (-2.0, 2.0)
    substeps: int = 2
    hht_alpha: float = -0.05
    track_cutoff_hz: float = 3000.0
    aligned_window_s: tuple[float, float] = (-0.01, 0.04)
    # values replacing the named set's (nested like the set: {"track": {"pad_stiffness_N_per_m": ...},
    # "contact": {"hertz_factor": ..., "x_shift_m": ...}}): a calibrated crossing is the set plus these
    parameter_overrides: dict = field(default_factory=dict)

    def validate(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ParameterError(f"direction must be one of {', '.join(DIRECTIONS)}, got {self.direction!r}")
        if self.track not in TRACKS:
            raise ParameterError(f"track must be one of {', '.join(TRACKS)}, got {self.track!r}")
        if self.vehicle not in VEHICLE_LEVELS:
            raise ParameterError(f"vehicle must be one of {', '.join(VEHICLE_LEVELS)}, got {self.vehicle!r}")
        if not (isinstance(self.speed_kmh, (int, float)) and 1.0 <= self.speed_kmh <= 400.0):
            raise ParameterError(f"speed_kmh must be within [1, 400], got {self.speed_kmh!r}")
        if not math.isfinite(float(self.lateral_mm)) or abs(self.lateral_mm) > 30.0:
            raise ParameterError(f"lateral_mm must be within [-30, 30] mm, got {self.lateral_mm!r}")
        if int(self.wheels) != self.wheels or not 1 <= self.wheels <= 100000:
            raise ParameterError(f"wheels must be a positive integer, got {self.wheels!r}")
        lo, hi = self.x_window_m
        if not lo < hi:
            raise ParameterError(f"x_window_m must be (min, max) with min < max, got {self.x_window_m}")
        try:
            n = float(self.angle.split(":")[1]) if self.angle.startswith("1:") else float("nan")
        except (IndexError, ValueError):
            n = float("nan")
        if not (math.isfinite(n) and n > 1):
            raise ParameterError(f"angle must be written 1:N with N > 1, got {self.angle!r}")
        for item in self.effects:
            if not (isinstance(item, (tuple, list)) and len(item) == 2 and isinstance(item[1], dict)):
                raise ParameterError(f"each effect must be (id, {{param: value}}), got {item!r}")
        if not isinstance(self.parameter_overrides, dict) or not all(
                isinstance(v, dict) for v in self.parameter_overrides.values()):
            raise ParameterError("parameter_overrides must map a section of the parameter set to {name: value}")

    @staticmethod
    def parse_effect(text: str) -> tuple[str, dict]:
        """``ID:key=value,key=lo:hi`` -> (id, params). Values are numbers, ranges or (profiles) a path."""
        effect_id, _, rest = text.partition(":")
        effect_id = effect_id.strip()
        if effect_id not in EFFECTS:
            raise ParameterError(f"unknown effect {effect_id!r} in --effect {text!r}; known: {', '.join(EFFECTS)}")
        params: dict = {}
        for item in filter(None, (s.strip() for s in rest.split(","))):
            key, eq, value = item.partition("=")
            if not eq or not key:
                raise ParameterError(f"--effect {text!r}: {item!r} is not key=value")
            key = key.strip()
            value = value.strip()
            if key == "profiles":
                params[key] = value
            elif ":" in value:
                a, _, b = value.partition(":")
                params[key] = (_number(a, text, key), _number(b, text, key))
            else:
                params[key] = _number(value, text, key)
        make_effect(effect_id, **params)  # validate now, name the bad value
        return effect_id, params

    @classmethod
    def from_dict(cls, data: dict) -> "SimulationOptions":
        """Options from a JSON object with the ``shm simulate`` names (REST ``POST .../simulations``).

        Keys are the CLI option names with ``_`` (``speed_kmh``, ``lateral_mm``,
        ...); ``effects`` (or ``effect``) is a list of ``"ID:key=value,..."``
        strings or ``[id, {params}]`` pairs. Unknown keys raise ParameterError.
        """
        if not isinstance(data, dict):
            raise ParameterError("simulation options must be a JSON object")
        data = dict(data)
        raw = list(data.pop("effects", []) or []) + list(data.pop("effect", []) or [])
        fields = set(cls.__dataclass_fields__) - {"effects"}
        unknown = sorted(set(data) - fields)
        if unknown:
            raise ParameterError(f"unknown simulation option(s) {', '.join(unknown)}; known: {', '.join(sorted(fields))}")
        effects = []
        for item in raw:
            if isinstance(item, str):
                effects.append(cls.parse_effect(item))
            elif isinstance(item, (list, tuple)) and len(item) == 2 and isinstance(item[1], dict):
                params = {k: tuple(v) if isinstance(v, list) else v for k, v in item[1].items()}
                make_effect(str(item[0]), **params)
                effects.append((str(item[0]), params))
            else:
                raise ParameterError(f"effect {item!r} is neither 'ID:key=value' nor [id, {{params}}]")
        for key in ("x_window_m", "aligned_window_s"):
            if key in data and isinstance(data[key], list):
                data[key] = tuple(data[key])
        options = cls(effects=effects, **data)
        options.validate()
        return options

    @classmethod
    def from_cli_effects(cls, effect_texts=(), **kwargs) -> "SimulationOptions":
        """Options with ``effects`` parsed from ``--effect`` strings (``ID:key=value,...``)."""
        effects = list(kwargs.pop("effects", []))
        effects += [cls.parse_effect(t) for t in effect_texts or ()]
        return cls(effects=effects, **kwargs)


def _number(value: str, text: str, key: str) -> float:
    try:
        v = float(value)
    except ValueError:
        raise ParameterError(f"--effect {text!r}: {key}={value!r} is not a number") from None
    return v


# ---------------------------------------------------------------- contact table

@functools.lru_cache(maxsize=16)
def _contact_table_cached(angle: str, rail: str, profiles_key: str | None, profiles_json: str | None):
    try:
        from sim import geometry  # noqa: F401  (the geometry engineer's package)
        from sim.contact import build_contact_table
    except ImportError:
        build_contact_table = None
    if build_contact_table is not None:
        if profiles_json is not None:
            surface = geometry.load_profiles(json.loads(profiles_json))
        else:
            surface = geometry.designed_crossing(angle=angle, rail=rail)
        return build_contact_table(surface), "geometry"
    if profiles_json is not None:
        raise ParameterError("measured profiles need sim.geometry, which this build does not have")
    from sim.track.analytic_contact import analytic_contact_table

    return analytic_contact_table(angle_n=float(angle.split(":")[1])), "analytic stand-in (sim.track.analytic_contact)"


def contact_table_for(angle: str, rail: str, profiles=None):
    """The contact table of the designed crossing or of measured profiles (cached)."""
    if profiles is None:
        return _contact_table_cached(angle, rail, None, None)
    if isinstance(profiles, (str, Path)):
        path = Path(profiles)
        try:
            doc = json.loads(path.read_text())
        except FileNotFoundError:
            raise ParameterError(f"{path}: profiles file not found") from None
        except json.JSONDecodeError as exc:
            from sim.exceptions import ProfileError

            raise ProfileError(str(path), f"not valid JSON ({exc})") from None
    else:
        doc = profiles
    text = json.dumps(doc, sort_keys=True)
    return _contact_table_cached(angle, rail, hashlib.sha1(text.encode()).hexdigest(), text)


# ---------------------------------------------------------------- model building

@dataclass
class Case:
    options: SimulationOptions
    spec: ModelSpec
    track: Any
    vehicle: Any
    table: Any
    contact_source: str
    lateral_mean_mm: float
    lateral_std_mm: float
    plain_track_stiffness_N_per_m: float
    plain_track_damping_Ns_per_m: float
    supports: list

    @property
    def track_characteristics(self) -> dict:
        """Receptance peaks of the track at the sensor (rail beam) or under the wheel (moving track)."""
        cached = self.track.meta.get("_characteristics")
        if cached is None:
            if self.track.kind == "rail_beam":
                from sim.track.receptance import characteristic_frequencies_hz

                cached = characteristic_frequencies_hz(self.track, self.track.meta["sensor_x_m"])
            else:
                cached = {"peaks_hz": [round(float(f), 1) for f in self.track.frequencies_hz]}
            self.track.meta["_characteristics"] = cached
        return cached


def build_case(options: SimulationOptions) -> Case:
    """Parameters + effects -> track, vehicle and contact table (no time integration)."""
    options.validate()
    params = get_parameters(options.parameters)
    for section, values in options.parameter_overrides.items():
        params[section] = {**params.get(section, {}), **values}
    # a calibrated contact stiffness (contact.hertz_factor) that effects such as plasticity then scale
    spec = ModelSpec(parameters=params, hertz_factor=float(params.get("contact", {}).get("hertz_factor", 1.0)))
    for effect_id, effect_params in options.effects:
        effect = make_effect(effect_id, **effect_params)
        effect.apply(spec)
        spec.applied.append({"id": effect_id, "parameters": effect.params})
    tparams = params["track"]
    if options.track == "rail_beam":
        if tparams.get("kind") != "rail_beam":
            base = get_parameters("Wei2020_VIRM_54E1")["track"]
            # a moving-track set on the rail beam: keep its pad/ballast values, per rail seat
            share = float(tparams.get("rails_per_sleeper", 1))
            per_seat = {k: v / share if k in SHARED_SLEEPER_KEYS else v for k, v in tparams.items()}
            tparams = {**base, **{k: v for k, v in per_seat.items() if k in base and k != "kind"}}
        if options.rail in RAIL_SECTIONS:
            # the crossing block keeps its ratio to the plain rail (parameter set)
            area, second = RAIL_SECTIONS[options.rail]
            ratio = tparams["crossing_second_moment_m4"] / tparams["rail_second_moment_m4"]
            tparams = {**tparams, "rail_area_m2": area, "rail_second_moment_m4": second,
                       "crossing_second_moment_m4": ratio * second}
        removed = []
        supports_spec = []
        sleeper_x = build_rail_beam(tparams, options.track_cutoff_hz).sleeper_x_m
        for x_s, gap in spec.hanging_sleepers:
            i = int(np.argmin(np.abs(sleeper_x - x_s)))
            removed.append(i)
            supports_spec.append((i, gap))
        track = build_rail_beam(tparams, options.track_cutoff_hz, pad_factors=spec.pad_factors, ballast_removed=removed)
        supports = [
            ExplicitSupport(row=None, stiffness_N_per_m=track.ballast_stiffness_N_per_m,
                            damping_Ns_per_m=track.ballast_damping_Ns_per_m, gap_m=gap, name=f"sleeper_{i}")
            for i, gap in supports_spec
        ]
        for s, (i, _gap) in zip(supports, supports_spec):
            s.row = track.dof_rows[f"sleeper_{i}"]
    else:
        if "rail_mass_kg" not in tparams:
            raise ParameterError(f"parameter set {options.parameters} has no co-running track; use --track rail_beam")
        if spec.hanging_sleepers:
            raise ParameterError("hanging_sleeper needs a track fixed in space (track='rail_beam')")
        track = build_moving_track(tparams, pad_factors=spec.pad_factors)
        supports = []
    vehicle = build_vehicle(params["vehicle"], options.vehicle, load_factor=options.load_factor)
    if spec.wheelset_flexibility:
        _add_flexible_wheelset(vehicle, spec.wheelset_flexibility)
    table, source = contact_table_for(options.angle, options.rail, spec.profiles if spec.profiles is not None else options.profiles)
    cparams = params.get("contact", {})
    lat_mean = cparams.get("lateral_spread_mean_mm", 0.0) + spec.lateral_mean_change_mm
    lat_std = max(0.0, cparams.get("lateral_spread_std_mm", 0.0) + spec.lateral_std_change_mm)
    # Equivalent plain track for the wheels off the crossing: rail deflection
    # under the static load in series with the Hertz approach on plain rail.
    load = float(vehicle.static_wheel_loads_N[0])
    dampers = (tparams["pad_damping_Ns_per_m"], tparams["ballast_damping_Ns_per_m"])
    if track.kind == "rail_beam":
        deflection = static_rail_deflection_m(track, load, -3.0, full=False)
    else:
        side = track.meta["per_side"]  # one rail's share of a shared sleeper (sim.track.moving_track)
        deflection = load * (1 / side["pad_stiffness_N_per_m"] + 1 / side["ballast_stiffness_N_per_m"])
        dampers = (side["pad_damping_Ns_per_m"], side["ballast_damping_Ns_per_m"])
    vertical_hertz = table.hertz_N_per_m15[:, 0, :] * np.cos(table.contact_angle_rad[:, 0, :])
    hertz_plain = float(np.nanmax(np.where(np.isfinite(table.rise_mm[:, 0, :]), vertical_hertz, np.nan)))
    approach = (load / hertz_plain) ** (2 / 3)
    k_plain = load / (deflection + approach)
    # pad and ballast dampers in series (the sleeper's own motion neglected)
    c_plain = 1.0 / (1.0 / dampers[0] + 1.0 / dampers[1])
    return Case(options=options, spec=spec, track=track, vehicle=vehicle, table=table, contact_source=source,
                lateral_mean_mm=lat_mean, lateral_std_mm=lat_std, plain_track_stiffness_N_per_m=k_plain,
                plain_track_damping_Ns_per_m=c_plain,
                supports=supports)


def _add_flexible_wheelset(vehicle, flex: dict) -> None:
    """Split the leading wheel: the contact sits on a modal mass joined to the rigid axle."""
    axle = vehicle.wheel_dofs[0]
    m_w = vehicle.mass[axle, axle]
    r = flex["modal_mass_ratio"]
    m_mode = r * m_w
    vehicle.mass[axle, axle] = m_w - m_mode
    vehicle.gravity_force_N[axle] = -(m_w - m_mode) * GRAVITY_M_PER_S2
    name = vehicle.dof_names[axle].replace(".z", ".bending")
    dof = vehicle.add_dof(name, m_mode)
    k = m_mode * (2 * np.pi * flex["frequency_hz"]) ** 2
    c = 2 * flex["damping_ratio"] * math.sqrt(k * m_mode)
    vehicle.add_spring(dof, axle, k, c)
    vehicle.wheel_dofs[0] = dof
    vehicle.axlebox_dofs[0] = axle


# ---------------------------------------------------------------- running

def _wheel_path(options: SimulationOptions, n_out: int, substeps: int, output_step_s: float):
    speed = options.speed_kmh / 3.6
    lo, hi = options.x_window_m
    t_sub = np.arange(n_out * substeps + 1) * (output_step_s / substeps)
    if options.direction == "facing":
        return lo + speed * t_sub
    return hi - speed * t_sub


def as_built_sample(table, x_m: np.ndarray, lateral_mm: float, contact: dict):
    """The contact table as the crossing was built, at wheel positions ``x_m`` (m).

    ``contact.x_shift_m``: the running surface lies this far further along x than designed;
    ``contact.x_scale``: its lengths about ``contact.x_scale_centre_m`` (m from the TP) are this many times
    the designed ones (a shorter or longer dip between wing and nose); ``contact.rise_scale``: the parts'
    heights under the wheel are this many times the designed ones (a shallower or deeper dip). A few shape
    values of a crossing as built that the diagnosis calibrates without building new tables."""
    x_shift_m = float(contact.get("x_shift_m", 0.0))
    x_scale = float(contact.get("x_scale", 1.0))
    x_centre_m = float(contact.get("x_scale_centre_m", 0.0))
    rise_scale = float(contact.get("rise_scale", 1.0))
    if x_scale <= 0 or rise_scale <= 0:
        raise ParameterError(f"contact.x_scale and contact.rise_scale must be > 0, got {x_scale}, {rise_scale}")
    sample = table.at(x_centre_m + (np.asarray(x_m, float) - x_shift_m - x_centre_m) / x_scale, lateral_mm)
    return replace(sample, rise_mm=sample.rise_mm * rise_scale)


def run_case(case: Case, lateral_mm: np.ndarray, solver: HHTSolver | None = None):
    """Integrate the case for each lateral offset in ``lateral_mm`` (one batch) and return outputs."""
    options = case.options
    solver = solver or HHTSolver(alpha=options.hht_alpha, substeps=options.substeps)
    speed = options.speed_kmh / 3.6
    lo, hi = options.x_window_m
    n_out = int(math.ceil((hi - lo) / speed / solver.output_step_s))
    x_sub = _wheel_path(options, n_out, solver.substeps, solver.output_step_s)
    lateral_mm = np.atleast_1d(np.asarray(lateral_mm, dtype=float))
    B = len(lateral_mm)
    table = case.table
    P = len(table.parts)
    rise = np.empty((len(x_sub), B, P))
    hertz = np.empty((len(x_sub), B, P))
    contact = case.spec.parameters.get("contact", {})
    for b, lat in enumerate(lateral_mm):
        sample = as_built_sample(table, x_sub, float(lat), contact)
        r_mm = sample.rise_mm
        for modify in case.spec.rise_modifiers:
            r_mm = modify(x_sub, table.parts, r_mm)
        rise[:, b, :] = (r_mm * 1e-3).T
        # the wheel has a vertical freedom only: the load is carried by the normal force's vertical part
        hertz[:, b, :] = (sample.vertical_hertz_N_per_m15 * case.spec.hertz_factor).T
    rise[~np.isfinite(rise)] = -1.0  # absent part: a metre below reach
    t0 = time.perf_counter()
    asm = assemble(case.track, case.vehicle, x_sub, rise, hertz, case.supports,
                   case.plain_track_stiffness_N_per_m, case.plain_track_damping_Ns_per_m)
    asm.system.parts = tuple(table.parts)
    nt, n = asm.n_track, asm.system.n

    def on(part: int, row_track=None, dof=None):
        v = np.zeros(3 * n)
        if row_track is not None:
            v[part * n: part * n + nt] = row_track
        if dof is not None:
            v[part * n + dof] = 1.0
        return v

    observers = {
        "sensor_acc": on(2, row_track=case.track.sensor_row),
        "sensor_disp": on(0, row_track=case.track.sensor_row),
        "wheel_z": on(0, dof=asm.contact_dof),
        "wheel_acc": on(2, dof=asm.contact_dof),
        "axlebox_acc": on(2, dof=asm.axlebox_dof),
    }
    if "sleeper_0" in case.track.dof_rows and not case.track.fixed_in_space:
        observers["sleeper_acc"] = on(2, row_track=case.track.dof_rows["sleeper_0"])
    asm.system.observers = observers
    integ = solver.integrate(asm.system, n_out)
    elapsed = time.perf_counter() - t0
    x_out = x_sub[:: solver.substeps]
    return integ, x_out, elapsed, asm, solver


def simulate(options: SimulationOptions | None = None, **kwargs) -> SimulationResult:
    """Run one case (``wheels`` = 1) or a Monte Carlo over the lateral spread (``wheels`` > 1)."""
    options = options or SimulationOptions(**kwargs)
    case = build_case(options)
    if options.wheels == 1:
        # one ideal wheel at lateral_mm (seed 000), moved by a lateral_wheel_spread mean change
        lateral = np.array([options.lateral_mm + case.spec.lateral_mean_change_mm])
    else:
        rng = np.random.default_rng(options.seed)
        lateral = options.lateral_mm + case.lateral_mean_mm + case.lateral_std_mm * rng.standard_normal(options.wheels)
        lateral = np.clip(lateral, case.table.lateral_mm[0], case.table.lateral_mm[-1])
    from sim.montecarlo import run_batched

    integ, x_out, elapsed, asm, solver = run_batched(case, lateral)
    per_wheel = wheel_outputs(integ, x_out, options, asm)
    return SimulationResult.from_wheels(options, case, integ, x_out, per_wheel, lateral, elapsed, solver)


def simulate_train_passage(options: SimulationOptions, axle_positions_m, lateral_mm=None, load_factors=None,
                           pre_s: float = 0.5, post_s: float = 0.5, sample_rate_hz: float = 10000.0):
    """Sensor vertical acceleration (g) of a whole train at ``sample_rate_hz``.

    ``axle_positions_m``: distance of each axle behind the first (m, increasing).
    Each wheel's passage is simulated on its own (its own lateral offset and
    load factor; the leading-wheel model of :func:`simulate`) and the sensor
    responses are superposed at the times the wheels reach the sensor; the
    track is linear, and the wheels of one bogie (2.5 m apart) add little
    to each other's response at the sensor. Returns ``(time_s, sensor_g,
    wheel_times_s)`` with ``time_s = 0`` at the start of the record and
    ``wheel_times_s[k]`` when wheel k is at x = 0.
    """
    axles = np.asarray(axle_positions_m, dtype=float)
    n_w = len(axles)
    lateral_mm = np.zeros(n_w) if lateral_mm is None else np.asarray(lateral_mm, dtype=float)
    load_factors = np.ones(n_w) if load_factors is None else np.asarray(load_factors, dtype=float)
    if len(lateral_mm) != n_w or len(load_factors) != n_w:
        raise ParameterError("lateral_mm and load_factors need one value per axle")
    if abs(1e4 - sample_rate_hz) > 1e-6:
        raise ParameterError("the simulator writes at its output step, 10000 Hz")
    speed = options.speed_kmh / 3.6
    lo, hi = options.x_window_m
    t_zero_first = pre_s
    duration = pre_s + axles[-1] / speed + post_s
    n = int(round(duration * sample_rate_hz)) + 1
    signal = np.zeros(n)
    wheel_times = t_zero_first + axles / speed
    groups: dict[float, list[int]] = {}
    for k, lf in enumerate(load_factors):
        groups.setdefault(round(float(lf), 4), []).append(k)
    for lf, idx in groups.items():
        opt = SimulationOptions(**{**asdict(options), "load_factor": lf, "wheels": 1, "effects": list(options.effects)})
        case = build_case(opt)
        from sim.montecarlo import run_batched

        integ, x_out, _, _, _ = run_batched(case, lateral_mm[idx])
        acc_g = integ.observed["sensor_acc"] / GRAVITY_M_PER_S2
        # time at which this wheel passes x = 0 inside its own run
        t_x0 = (0.0 - lo) / speed if options.direction == "facing" else (hi - 0.0) / speed
        # 5 ms cosine tapers at both ends of each wheel's window so that its
        # start-up and its cut at x = +-2 m do not step the sum.
        taper = np.ones(acc_g.shape[0])
        n_t = min(50, acc_g.shape[0] // 4)
        ramp = 0.5 * (1 - np.cos(np.pi * np.arange(n_t) / n_t))
        taper[:n_t], taper[-n_t:] = ramp, ramp[::-1]
        for j, k in enumerate(idx):
            start = int(round((wheel_times[k] - t_x0) * sample_rate_hz))
            seg = (acc_g[:, j] - acc_g[0, j]) * taper
            a, b = max(start, 0), min(start + len(seg), n)
            if b > a:
                signal[a:b] += seg[a - start: b - start]
    time_s = np.arange(n) / sample_rate_hz
    return time_s, signal, wheel_times
