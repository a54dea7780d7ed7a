"""Server-rendered HTML of the report page and the crossing list (no JavaScript).

Plots are inline SVG data in ``<img>`` elements, so one page is one file that
reads on a laptop and prints on A4 (the print stylesheet keeps each figure on
one page).
"""

from __future__ import annotations

import base64
from html import escape
from pathlib import Path

from service.report.plots import render_all

STAGE_LABEL = {
    "as_designed": ("as designed", "#1e8449"),
    "moderate_degradation": ("moderate degradation", "#b7950b"),
    "degraded": ("degraded", "#ca6f1e"),
    "highly_degraded": ("highly degraded", "#a93226"),
}

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1b1b1b;
       max-width: 60rem; margin: 1.5rem auto; padding: 0 1rem; line-height: 1.45; }
h1 { font-size: 1.6rem; margin-bottom: .2rem; } h2 { font-size: 1.2rem; margin-top: 2rem;
     border-bottom: 1px solid #ccc; padding-bottom: .2rem; }
.stage { display: inline-block; color: #fff; padding: .25rem .7rem; border-radius: .3rem; font-weight: 600; }
.meta { color: #555; font-size: .9rem; }
table { border-collapse: collapse; width: 100%; font-size: .9rem; margin: .5rem 0; }
th, td { border: 1px solid #ccc; padding: .3rem .5rem; text-align: left; vertical-align: top; }
th { background: #f2f2f2; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1rem 0; } figure img { width: 100%; max-width: 52rem; height: auto; border: 1px solid #eee; }
figcaption { font-size: .9rem; color: #333; } .absent { color: #777; font-style: italic; }
a { color: #1f5fbf; }
@media print { body { max-width: none; margin: 0; font-size: 10pt; } a { color: inherit; text-decoration: none; }
  figure, table, .keep { break-inside: avoid; page-break-inside: avoid; } h2 { break-after: avoid; }
  .stage { -webkit-print-color-adjust: exact; print-color-adjust: exact; } }
"""


NAV = '<p class="meta"><a href="/crossings">all crossings</a> &middot; <a href="/logout">log out</a></p>'


def _page(title: str, body: str, *, refresh_s: int | None = None) -> str:
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><link rel="icon" href="data:,">'
            + (f'<meta http-equiv="refresh" content="{int(refresh_s)}">' if refresh_s else "")
            + f"<title>{escape(title)}</title><style>{CSS}</style></head><body>{body}</body></html>\n")


def _num(value, digits: int = 3, unit: str = "") -> str:
    if value is None:
        return "\u2013"
    if isinstance(value, (list, tuple)):
        return "\u2013".join(_num(v, digits) for v in value) + (f" {unit}" if unit else "")
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        return f"{value:.{digits}f}" + (f" {unit}" if unit else "")
    return escape(str(value))


def stage_badge(stage: str | None) -> str:
    label, colour = STAGE_LABEL.get(stage or "", (stage or "not assessed", "#777"))
    return f'<span class="stage" style="background:{colour}">{escape(label)}</span>'


def _indicator_rows(doc: dict) -> str:
    m = doc["measured"]
    d = doc["simulated"]["designed"]
    w = doc["simulated"].get("worn") or {}
    rows = [
        ("wheels used", _num(m.get("n_wheels"), 0), _num(d.get("n_wheels"), 0), _num(w.get("n_wheels"), 0)),
        ("impact acceleration mean (g)", _num(m.get("impact_g_mean"), 1), _num(d.get("impact_g"), 1), _num(w.get("impact_g"), 1)),
        ("impact acceleration std (g)", _num(m.get("impact_g_std"), 1), _num(d.get("impact_g_std"), 1), _num(w.get("impact_g_std"), 1)),
        ("impact location mean (m)", _num(m.get("impact_x_m_mean")), _num(d.get("impact_x_m")), _num(w.get("impact_x_m"))),
        ("fatigue area (m)", _num(m.get("fatigue_area_m")), _num(d.get("fatigue_area_m")), _num(w.get("fatigue_area_m"))),
        ("fatigue area size (m)", _num(m.get("fatigue_area_size_m")), _num(d.get("fatigue_area_size_m")), _num(w.get("fatigue_area_size_m"))),
        ("transition region (m)", "\u2013", _num(d.get("transition_region_m")), _num(w.get("transition_region_m"))),
        ("peak contact force (kN)", "\u2013", _num(d.get("peak_contact_force_kN"), 0), _num(w.get("peak_contact_force_kN"), 0)),
        ("irregular-contact ratio", _num(m.get("irregular_contact_ratio"), 2), "\u2013", "\u2013"),
    ]
    body = "".join(f"<tr><th>{escape(r[0])}</th>" + "".join(f'<td class="num">{c}</td>' for c in r[1:]) + "</tr>" for r in rows)
    return ("<table><thead><tr><th>indicator</th><th>measured</th><th>designed simulation</th>"
            f"<th>worn simulation</th></tr></thead><tbody>{body}</tbody></table>")


def _evidence_text(evidence: dict) -> str:
    parts = []
    if evidence.get("text"):
        parts.append(escape(evidence["text"]))
    for why in evidence.get("signature", []):
        parts.append(escape(why))
    if evidence.get("residuals"):
        parts.append("residuals: " + escape(", ".join(evidence["residuals"])))
    if "transition_region_m" in evidence:
        tr = evidence["transition_region_m"]
        parts.append(f"transition region {_num(tr['designed'])} m designed, {_num(tr['worn'])} m worn")
    if "peak_contact_force_kN" in evidence:
        f = evidence["peak_contact_force_kN"]
        parts.append(f"peak contact force {_num(f['designed'], 0)} kN designed, {_num(f['worn'], 0)} kN worn")
    return "<br>".join(parts)


def report_page(doc: dict) -> str:
    """The report page of one crossing from its report document."""
    cid = doc.get("crossing_id") or "crossing"
    period = doc.get("period") or {}
    versions = doc.get("versions") or {}
    out = [NAV,
           f"<h1>Crossing {escape(cid)}</h1>",
           f'<p>{stage_badge(doc.get("stage"))} &nbsp; trend: <strong>{escape(str(doc.get("trend")))}</strong></p>',
           f'<p class="meta">period {escape(str(period.get("from", "?")))} to {escape(str(period.get("to", "?")))}; '
           f'{_num(doc["measured"].get("n_wheels"), 0)} regular unclipped wheels used of '
           f'{_num(doc["measured"].get("n_wheels_all"), 0)}; direction {escape(str(doc["measured"].get("direction")))}; '
           f'speed band {_num(doc["measured"].get("speed_kmh"), 0, "km/h")}</p>']
    if doc.get("mode") == "history":
        ref_period = (doc.get("reference") or {}).get("period") or {}
        mode_text = (f"history mode: decided against the reference period {ref_period.get('from', '?')} to "
                     f"{ref_period.get('to', '?')}; margins are the sampling uncertainty of both periods")
    else:
        mode_text = ("design mode: decided against the designed simulation; margins are the model's error "
                     "against seed 000")
    out.append(f'<p class="meta">{escape(mode_text)}</p>')
    out.append('<h2>Why this stage</h2><ul class="keep">' + "".join(f"<li>{escape(t)}</li>" for t in doc.get("decided_by", [])) + "</ul>")
    crit = "".join(f'<tr><td>{escape(c["criterion"])}</td><td>{escape(c["text"])}</td><td>{"yes" if c["met"] else "no"}</td>'
                   f'<td>{escape(c["implies"])}</td></tr>' for c in doc.get("criteria", []))
    out.append("<table><thead><tr><th>criterion</th><th>numbers</th><th>met</th><th>implies</th></tr></thead>"
               f"<tbody>{crit}</tbody></table>")
    trend_text = (doc.get("trend_evidence") or {}).get("text")
    if trend_text:
        out.append(f"<p>Trend: {escape(trend_text)}.</p>")
    out.append("<h2>Damage sources</h2>")
    if doc.get("damage_sources"):
        rows = "".join(f'<tr><td class="num">{s["rank"]}</td><td><code>{escape(s["id"])}</code></td><td>{escape(s["status"])}</td>'
                       f'<td>{_evidence_text(s.get("evidence", {}))}</td></tr>' for s in doc["damage_sources"])
        out.append(f"<table><thead><tr><th>rank</th><th>source</th><th>status</th><th>evidence</th></tr></thead><tbody>{rows}</tbody></table>")
    else:
        out.append("<p>None: the crossing behaves as designed.</p>")
    if doc.get("residuals"):
        rows = "".join(f'<tr><td><code>{escape(r["indicator"])}</code></td><td>{escape(r["text"])}</td>'
                       f'<td>{escape(", ".join(r.get("suspected_sources", [])))}</td></tr>' for r in doc["residuals"])
        out.append("<h2>Unexplained residuals (handed to the diagnosis)</h2><table><thead><tr><th>indicator</th><th>what disagrees</th>"
                   f"<th>suspected sources</th></tr></thead><tbody>{rows}</tbody></table>")
    out.append("<h2>Indicators, measured and simulated</h2>" + _indicator_rows(doc))
    out.append("<h2>Plots</h2>")
    for name, (title, svg) in render_all(doc).items():
        if svg is None:
            out.append(f'<figure id="plot-{name}" class="plot-absent"><figcaption>{escape(title)}: '
                       f'<span class="absent">{escape(_absent_reason(name, doc))}</span></figcaption></figure>')
            continue
        data = base64.b64encode(svg.encode()).decode()
        out.append(f'<figure id="plot-{name}"><img class="plot" alt="{escape(title)}" src="data:image/svg+xml;base64,{data}">'
                   f"<figcaption>{escape(title)}</figcaption></figure>")
    out.append(diagnosis_section(doc.get("diagnosis"), cid))
    scale = doc.get("scale") or {}
    if scale:
        rows = "".join(f"<tr><td><code>{escape(k)}</code></td><td class='num'>{_num(scale.get(k), 2)}</td><td>{escape(v)}</td></tr>"
                       for k, v in scale.get("sources", {}).items())
        out.append("<h2>Condition scale</h2><table class='keep'><thead><tr><th>threshold</th><th>value</th><th>source</th></tr>"
                   f"</thead><tbody>{rows}</tbody></table>")
    if versions:
        out.append('<p class="meta">versions: ' + "; ".join(f"{escape(str(k))}: {escape(_version_text(v))}"
                                                          for k, v in versions.items() if v is not None) + "</p>")
    return _page(f"Crossing {cid}: condition report", "".join(out))


CHECK_TEXT = {   # service.diagnosis.fitting.decide, in words
    "change_exceeds_sampling": "the measured change exceeds sampling (at least 3 noise floors)",
    "signature_present": "the mechanism's signature is present in the measured change (screening)",
    "improves_by_floors": "the drop of the misfit exceeds 3 noise floors",
    "halves_misfit": "the fitted effect explains at least half of the measured change (fit after at most half of before)",
    "unambiguous": "no other mechanism comes within 3 noise floors of it",
}


def _significance_text(diagnosis: dict) -> str:
    sig = diagnosis.get("significance") or {}
    checks = sig.get("checks") or {}
    numbers = f"fit before {_num(sig.get('fit_before'))}, noise floor {_num(sig.get('noise_floor'), 4)}"
    failed = [CHECK_TEXT.get(k, k) for k, ok in checks.items() if not ok]
    if diagnosis.get("mechanism") == "none":
        why = "; ".join(escape(t) for t in failed) or escape(str(sig.get("why") or "no candidate was fitted"))
        return f"No mechanism improves the fit significantly. Not met: {why} ({numbers})."
    return f"Significant: all {len(checks)} checks of the rule met ({numbers})."


def _diagnosis_plot(path) -> str:
    """The before/after PNG the diagnosis job stored, inlined; empty when it stored none (no diagnosis is run here)."""
    if not path:
        return ""
    file = Path(path)
    if file.suffix.lower() != ".png" or not file.is_file():
        return f'<p class="absent">the before/after plot {escape(file.name)} is no longer stored</p>'
    data = base64.b64encode(file.read_bytes()).decode()
    title = "Diagnosis: measured against simulated, before and after the fitted effect, the located mismatch shaded"
    return (f'<figure id="plot-diagnosis"><img class="diagnosis-plot" alt="{escape(title)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{escape(title)}</figcaption></figure>')


def diagnosis_section(diagnosis: dict | None, crossing_id: str) -> str:
    """The report page's diagnosis section from ``doc["diagnosis"]`` (service.report.routes.latest_diagnosis)."""
    out = ['<h2 id="diagnosis">Diagnosis: model discrepancy</h2>']
    if not diagnosis or diagnosis.get("status") != "done":
        how = (diagnosis or {}).get("how_to_run") or [f"POST /api/v1/crossings/{crossing_id}/diagnoses", "shm diagnose"]
        out.append('<p class="absent">No diagnosis has been run for this crossing.</p>'
                   "<p>Run one with " + " or ".join(f"<code>{escape(h)}</code>" for h in how) + ".</p>")
        return "".join(out)
    mechanism = diagnosis.get("mechanism") or "none"
    fit = diagnosis.get("fit") or {}
    n = diagnosis.get("n_wheels") or {}
    out.append(f'<p class="meta">diagnosis job {escape(str(diagnosis.get("job_id")))} finished '
               f'{escape(str(diagnosis.get("diagnosed_at")))}; {_num(n.get("under_test"), 0)} wheels under test against '
               f'{_num(n.get("baseline"), 0)} baseline wheels</p>')
    out.append(f'<p class="keep">Missing physics: <strong><code>{escape(mechanism)}</code></strong>. '
               f"{_significance_text(diagnosis)}</p>")
    params = diagnosis.get("parameters") or {}
    if params:
        rows = "".join(f'<tr><td><code>{escape(k)}</code></td><td class="num">{_num(v, 4)}</td></tr>' for k, v in params.items())
        out.append(f"<table><thead><tr><th>parameter</th><th>fitted value</th></tr></thead><tbody>{rows}</tbody></table>")
    out.append(f'<p>Fit (<code>{escape(str(fit.get("metric")))}</code>, lower is better): before '
               f'<strong>{_num(fit.get("before"))}</strong> \u2192 after <strong>{_num(fit.get("after"))}</strong>.</p>')
    rows = "".join(f'<tr><td><code>{escape(r["mechanism"])}</code></td><td class="num">{_num(r.get("fit_after"))}</td>'
                   f'<td class="num">{_num(r.get("score"))}</td></tr>' for r in diagnosis.get("ranking") or [])
    out.append("<table><thead><tr><th>candidate mechanism</th><th>fit_after</th><th>score (with parameter penalty)</th>"
               f"</tr></thead><tbody>{rows}</tbody></table>")
    m = diagnosis.get("mismatch") or {}
    t = m.get("time_s_after_impact")
    t_ms = [v * 1e3 for v in t] if t else None
    out.append("<table><thead><tr><th>located mismatch</th><th>where</th></tr></thead><tbody>"
               f'<tr><td>impact locations x</td><td class="num">{_num(m.get("x_m"), 3, "m")}</td></tr>'
               f'<tr><td>time window after the impact</td><td class="num">{_num(t_ms, 1, "ms")}</td></tr>'
               f'<tr><td>frequency band</td><td class="num">{_num(m.get("band_hz"), 0, "Hz")}</td></tr></tbody></table>')
    fed = (m.get("indicators") or {}).get("comparator_residuals") or {}
    if fed:
        items = "".join(f"<li><code>{escape(k)}</code>: {escape(str(v.get('text') or v))}</li>" for k, v in fed.items())
        out.append(f"<p>The comparator's unexplained residuals for this crossing:</p><ul>{items}</ul>")
    out.append(_diagnosis_plot(diagnosis.get("plot")))
    return "".join(out)


def _version_text(value) -> str:
    if isinstance(value, dict):
        keys = ("track", "vehicle", "parameters", "contact")
        picked = [str(value[k]) for k in keys if value.get(k)]
        return ", ".join(picked) or ", ".join(f"{k}={v}" for k, v in value.items())
    return str(value)


def _absent_reason(name: str, doc: dict) -> str:
    if name == "contact_forces":
        return "no simulated contact forces in this report"
    if name == "indicator_trends":
        return "no per-day indicators"
    return "no data for this plot"


def crossing_list_page(crossings: list[dict]) -> str:
    """``[{"id", "stage", "trend", "assessed_at", "crossing_angle", "rail_profile"}, ...]`` as a table of links."""
    if not crossings:
        body = NAV + "<h1>Crossings</h1><p>No crossings registered.</p>"
        return _page("Crossings", body)
    rows = "".join(
        f'<tr><td><a href="/crossings/{escape(c["id"])}">{escape(c["id"])}</a></td>'
        f'<td>{escape(str(c.get("crossing_angle") or ""))} {escape(str(c.get("rail_profile") or ""))}</td>'
        f'<td>{stage_badge(c.get("stage"))}</td><td>{escape(str(c.get("trend") or ""))}</td>'
        f'<td>{escape(str(c.get("assessed_at") or "not assessed"))}</td></tr>' for c in crossings)
    body = (NAV + "<h1>Crossings</h1><table><thead><tr><th>crossing</th><th>type</th><th>stage</th><th>trend</th>"
            f"<th>assessed</th></tr></thead><tbody>{rows}</tbody></table>")
    return _page("Crossings", body)


PENDING_HEADLINE = {
    "computing": "The report is being computed.",
    "insufficient_data": "Not enough wheels for an assessment yet.",
    "failed": "The assessment of the current recordings failed.",
    "no_recordings": "No ingested recording yet.",
}


def pending_page(state: dict, detail: str) -> str:
    """The page of a crossing without a current report: why, and what exists (recordings, wheels, indicators).

    ``state`` is :func:`service.report.reports.report_state`'s answer; ``detail`` says why in one sentence.
    """
    cid = state.get("crossing_id") or "crossing"
    out = [NAV, f"<h1>Crossing {escape(cid)}</h1>",
           f'<p class="keep" id="report-status"><strong>{escape(PENDING_HEADLINE.get(state["status"], ""))}</strong> '
           f"{escape(detail[:1].upper() + detail[1:])}.</p>"]
    if state["status"] == "computing":
        out.append('<p class="meta">This page reloads itself every 10 s until the report is there.</p>')
    previous = state.get("previous")
    if previous:
        out.append(f'<p>The last report (assessment job {escape(str(previous.get("job_id")))}, '
                   f'{escape(str(previous.get("assessed_at")))}, on fewer recordings): {stage_badge(previous.get("stage"))}'
                   f' &nbsp; trend: {escape(str(previous.get("trend")))}</p>')
    recordings = state.get("recordings") or {}
    by_status = recordings.get("by_status") or {}
    status_text = ", ".join(f"{n} {escape(str(s))}" for s, n in sorted(by_status.items())) or "none"
    scope = " after the reference period" if state.get("after_reference_period") else ""
    out.append("<h2>What exists</h2>"
               f"<p>Recordings: {status_text}; {int(recordings.get('assessed', 0))} ingested{scope} "
               "would be assessed.</p>")
    wheels = state.get("wheels") or {}
    per_direction = wheels.get("regular_by_direction") or {}
    rows = "".join(f'<tr><td>{escape(str(d))}</td><td class="num">{int(n)}</td></tr>' for d, n in sorted(per_direction.items()))
    out.append(f"<p>Wheels: {int(wheels.get('n_wheels_all') or 0)} in those recordings; the assessment needs "
               f"{int(state.get('needed_wheels') or 0)} regular unclipped wheels in one direction, "
               f"{int(state.get('regular_wheels') or 0)} so far.</p>")
    if rows:
        out.append("<table><thead><tr><th>direction</th><th>regular unclipped wheels</th></tr></thead>"
                   f"<tbody>{rows}</tbody></table>")
    indicators = (state.get("indicators") or {}).get("indicators")
    if indicators:
        table = [("wheels used (regular, unclipped)", _num(indicators.get("n_wheels"), 0)),
                 ("wheels, all", _num(indicators.get("n_wheels_all"), 0)),
                 ("impact acceleration mean (g)", _num(indicators.get("impact_g_mean"), 1)),
                 ("impact acceleration std (g)", _num(indicators.get("impact_g_std"), 1)),
                 ("fatigue area (m)", _num(indicators.get("fatigue_area_m"))),
                 ("fatigue area size (m)", _num(indicators.get("fatigue_area_size_m"))),
                 ("irregular-contact ratio", _num(indicators.get("irregular_contact_ratio"), 2))]
        body = "".join(f'<tr><th>{escape(k)}</th><td class="num">{v}</td></tr>' for k, v in table)
        out.append(f'<h2>Indicators of every stored wheel</h2><table class="keep" id="indicators"><tbody>{body}</tbody></table>')
        days = (state.get("indicators") or {}).get("per_day") or []
        if days:
            rows = "".join(f'<tr><td>{escape(str(d.get("day")))}</td><td class="num">{_num(d.get("n_wheels"), 0)}</td>'
                           f'<td class="num">{_num(d.get("impact_g_mean"), 1)}</td></tr>' for d in days)
            out.append("<table><thead><tr><th>day</th><th>wheels used</th><th>impact mean (g)</th></tr></thead>"
                       f"<tbody>{rows}</tbody></table>")
    refresh = 10 if state["status"] == "computing" else None
    return _page(f"Crossing {cid}: condition report", "".join(out), refresh_s=refresh)


def logged_out_page() -> str:
    return _page("Logged out", '<h1>Logged out</h1><p>The key is no longer kept by this browser. '
                 'Open a page with <code>?key=&lt;your key&gt;</code> to see the reports again, '
                 'for instance <a href="/crossings">/crossings?key=...</a>.</p>')
