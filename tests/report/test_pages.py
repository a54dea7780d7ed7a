"""Report page and crossing list: every plot rendered, the deciding numbers shown."""

import re
import xml.etree.ElementTree as ET

from service.report import html, plots


def test_every_plot_renders_as_svg(report_doc):
    rendered = plots.render_all(report_doc)
    assert set(rendered) == set(plots.PLOTS)
    for name, (_title, svg) in rendered.items():
        assert svg is not None, name
        root = ET.fromstring(svg)
        assert root.tag.endswith("svg")
        assert len(root.findall(".//{http://www.w3.org/2000/svg}path")) > 5, name


def test_plots_absent_without_their_data(report_doc):
    bare = {k: v for k, v in report_doc.items() if k not in ("plot_data", "per_day")}
    bare["simulated"] = dict(report_doc["simulated"], worn=None)
    rendered = plots.render_all(bare)
    assert rendered["impact_histogram"][1] is None and rendered["contact_forces"][1] is None
    assert rendered["transition_regions"][1] is not None  # from the simulated indicators alone
    page = html.report_page(bare)
    assert "no per-day indicators" in page


def test_report_page_shows_stage_sources_residuals(report_doc):
    page = html.report_page(report_doc)
    assert "highly degraded" in page and "rail_geometry_wear" in page and "hanging_sleeper" in page
    assert len(re.findall(r'<img class="plot"', page)) == len(plots.PLOTS)
    assert "+68 %" in page  # the threshold that applies is printed with the numbers
    assert "@media print" in page


def test_crossing_list_links_each_report():
    page = html.crossing_list_page([{"id": "XO-1", "stage": "degraded"}, {"id": "XO-2", "stage": None}])
    assert 'href="/crossings/XO-1"' in page and 'href="/crossings/XO-2"' in page
    assert "not assessed" in page


def test_diagnosis_section_shows_the_stored_diagnosis(report_doc, diagnosis_result):
    diagnosis = dict(diagnosis_result, status="done", job_id="job-1", diagnosed_at="2026-12-13T15:00:00Z")
    page = html.report_page(dict(report_doc, diagnosis=diagnosis))
    section = page[page.index('id="diagnosis"'):]
    assert f"<code>{diagnosis_result['mechanism']}</code>" in section
    for row in diagnosis_result["ranking"]:
        assert f"<code>{row['mechanism']}</code></td><td class=\"num\">{row['fit_after']:.3f}</td>" in section
        assert f"{row['score']:.3f}" in section
    fit = diagnosis_result["fit"]
    assert f"{fit['before']:.3f}</strong> \u2192 after <strong>{fit['after']:.3f}" in section
    assert fit["metric"] in section
    if diagnosis_result["mismatch"]["band_hz"]:
        lo, hi = diagnosis_result["mismatch"]["band_hz"]
        assert f"{lo:.0f}\u2013{hi:.0f} Hz" in section
    assert section.count('<img class="diagnosis-plot"') == 1 and "data:image/png;base64," in section
    for name in diagnosis_result["parameters"]:
        assert f"<code>{name}</code>" in section
    # the assessment's plots are still the only img.plot elements
    assert len(re.findall(r'<img class="plot"', page)) == len(plots.PLOTS)


def test_diagnosis_section_none_states_the_significance_rule(diagnosis_none_result):
    assert diagnosis_none_result["mechanism"] == "none"
    declined = dict(diagnosis_none_result, status="done", job_id="job-2", diagnosed_at="2026-12-13T15:00:00Z")
    section = html.diagnosis_section(declined, "XO-TEST-1")
    assert "<code>none</code>" in section and "No mechanism improves the fit significantly" in section
    failed = [k for k, ok in diagnosis_none_result["significance"]["checks"].items() if not ok]
    assert failed and all(html.CHECK_TEXT[k] in section for k in failed)
    assert "diagnosis-plot" not in section and "<th>fitted value</th>" not in section


def test_diagnosis_section_without_a_diagnosis_says_how_to_run_one(report_doc):
    page = html.report_page(report_doc)
    assert "No diagnosis has been run" in page
    assert "/api/v1/crossings/XO-TEST-1/diagnoses" in page and "shm diagnose" in page
