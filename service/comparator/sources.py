"""Damage sources and unexplained residuals (seed 000 section 4.2).

With measured profiles the worn crossing is simulated too. A worn simulation
that reproduces the measured impact level verifies ``rail_geometry_wear`` as
the primary source; what the worn model still gets wrong is a residual,
named, and handed to the diagnosis (``service.diagnosis``) together with the
mechanisms of ``diagnosis.md`` whose signature fits it.
"""

from __future__ import annotations

from service.comparator import scale
from service.comparator.indicators import MeasuredIndicators, SimulatedIndicators

# Residual indicator -> mechanisms (diagnosis.md ids) whose signature it fits, and why.
SUSPECTS: dict[str, list[tuple[str, str]]] = {
    "impact_x_m": [
        ("hanging_sleeper", "impact location shifted from the model's: uneven ballast settlement (seed 000 section 4.2.2) "
                            "moves the wheel's landing on the crossing"),
    ],
    "impact_g_excess": [
        ("rail_pad_degradation", "rail acceleration above the model's: degraded pads give a higher rail acceleration"),
        ("hanging_sleeper", "a voided sleeper adds low-frequency response and a second impact"),
        ("surface_irregularity", "short-wave running-surface irregularity adds impact energy"),
    ],
    "impact_g_deficit": [
        ("contact_plasticity", "rail acceleration below the model's: energy lost to plastic deformation at the contact"),
        ("lateral_wheel_spread", "a wider lateral spread of the wheels spreads and lowers the impacts"),
    ],
}


def _wear_evidence(measured: MeasuredIndicators, designed: SimulatedIndicators, worn: SimulatedIndicators) -> dict:
    mu, sigma = measured.impact_g_mean, measured.impact_g_std
    excess = mu - designed.impact_g
    explained = (worn.impact_g - designed.impact_g) / excess if excess > 0 else None
    band = [mu - scale.REPRODUCED_BAND_SIGMAS * sigma, mu + scale.REPRODUCED_BAND_SIGMAS * sigma]
    evidence = {
        "measured_impact_g_mean": mu,
        "measured_impact_g_std": sigma,
        "designed_impact_g": designed.impact_g,
        "worn_impact_g": worn.impact_g,
        "measured_band_g": band,
        "reproduces_measured_impact": band[0] <= worn.impact_g <= band[1],
        "explained_fraction_of_increase": explained,
        "text": f"the worn-profile simulation gives {worn.impact_g:.1f} g against {designed.impact_g:.1f} g designed and "
                f"{mu:.1f} +/- {sigma:.1f} g measured"
                + (f": it explains {explained * 100:.0f} % of the increase" if explained is not None else ""),
    }
    if designed.transition_region_m and worn.transition_region_m:
        d0, d1 = designed.transition_region_m
        w0, w1 = worn.transition_region_m
        evidence["transition_region_m"] = {"designed": [d0, d1], "worn": [w0, w1]}
        evidence["transition_region_shift_m"] = (w0 + w1) / 2 - (d0 + d1) / 2
        evidence["transition_region_size_ratio"] = (w1 - w0) / (d1 - d0) if d1 > d0 else None
    if designed.peak_contact_force_kN is not None and worn.peak_contact_force_kN is not None:
        evidence["peak_contact_force_kN"] = {"designed": designed.peak_contact_force_kN, "worn": worn.peak_contact_force_kN}
    if worn.contact_loss_m:
        evidence["worn_contact_loss_m"] = worn.contact_loss_m
    return evidence


def residuals(measured: MeasuredIndicators, model: SimulatedIndicators, model_name: str, *,
              impact_margin_g: float = 0.0, location_margin_m: float = 0.0) -> list[dict]:
    """Indicators the given model (the one with everything known in it) still gets wrong.

    ``impact_margin_g`` (g) and ``location_margin_m`` (m): what the model may miss by without it meaning
    anything (the model's validated error in design mode, the sampling uncertainty in history mode); a
    residual must lie beyond them. The reported band and area are the measured ones, without the margins.
    """
    out: list[dict] = []
    mu, sigma = measured.impact_g_mean, measured.impact_g_std
    lo_g, hi_g = mu - scale.REPRODUCED_BAND_SIGMAS * sigma, mu + scale.REPRODUCED_BAND_SIGMAS * sigma
    if not lo_g - impact_margin_g <= model.impact_g <= hi_g + impact_margin_g:
        kind = "impact_g_excess" if mu > model.impact_g else "impact_g_deficit"
        out.append({
            "indicator": "impact_g_mean", "kind": kind, "model": model_name,
            "measured": mu, "measured_band": [lo_g, hi_g], "simulated": model.impact_g,
            "text": f"measured mean impact {mu:.1f} g outside the {model_name} model's reach: {model.impact_g:.1f} g "
                    f"is outside mu +/- sigma = {lo_g:.1f}-{hi_g:.1f} g",
        })
    if measured.fatigue_area_m is not None:
        lo, hi = measured.fatigue_area_m
        x = model.impact_x_m
        if not lo - location_margin_m <= x <= hi + location_margin_m:
            shift = x - hi if x > hi else x - lo
            out.append({
                "indicator": "impact_x_m", "kind": "impact_x_m", "model": model_name,
                "measured": [lo, hi], "simulated": x, "distance_outside_m": shift,
                "text": f"{model_name} simulated impact at {x:.3f} m lies outside the measured fatigue area "
                        f"{lo:.3f}-{hi:.3f} m ({shift * 1000:+.0f} mm)",
            })
    for r in out:
        r["handed_to"] = "diagnosis"
        r["suspected_sources"] = [mid for mid, _ in SUSPECTS[r["kind"]]]
    return out


def damage_sources(stage: str, measured: MeasuredIndicators, designed: SimulatedIndicators,
                   worn: SimulatedIndicators | None, *, names: tuple[str, str] = ("designed", "worn"),
                   impact_margin_g: float = 0.0, location_margin_m: float = 0.0) -> tuple[list[dict], list[dict]]:
    """(ranked damage sources, residuals). Empty lists for an as-designed crossing.

    ``designed`` is what the crossing should do without damage (the designed simulation, or in history mode
    the reference period), ``worn`` the model with the measured profiles (in history mode calibrated on the
    reference); ``names`` name them in the residuals. The margins are those of :func:`residuals`.
    """
    margins = {"impact_margin_g": impact_margin_g, "location_margin_m": location_margin_m}
    if stage == "as_designed":
        return [], []
    sources: list[dict] = []
    if worn is None:
        sources.append({
            "id": "rail_geometry_wear", "status": "suspected",
            "evidence": {
                "text": "no measured profiles: rail wear and deformation is the typical damage source of a regularly "
                        "degraded crossing (seed 000 section 4.2.1); measure the profiles of the critical sections "
                        "to verify it",
                "measured_impact_g_mean": measured.impact_g_mean, "designed_impact_g": designed.impact_g,
            },
        })
        found = residuals(measured, designed, names[0], **margins)
    else:
        evidence = _wear_evidence(measured, designed, worn)
        explained = evidence["explained_fraction_of_increase"]
        if evidence["reproduces_measured_impact"]:
            sources.append({"id": "rail_geometry_wear", "status": "verified", "evidence": evidence})
        elif explained is not None and explained > 0:
            sources.append({"id": "rail_geometry_wear", "status": "partial", "evidence": evidence})
        found = residuals(measured, worn, names[1], **margins)
    # Suspects of the residuals, in the order of the residuals, each once, with all its evidence.
    suspects: dict[str, dict] = {}
    for r in found:
        for mid, why in SUSPECTS[r["kind"]]:
            entry = suspects.setdefault(mid, {"id": mid, "status": "suspected", "handed_to": "diagnosis",
                                              "evidence": {"residuals": [], "signature": []}})
            entry["evidence"]["residuals"].append(r["indicator"])
            entry["evidence"]["signature"].append(why)
    listed = {s["id"] for s in sources}
    sources.extend(s for mid, s in suspects.items() if mid not in listed)
    for rank, s in enumerate(sources, start=1):
        s["rank"] = rank
    return sources, found
