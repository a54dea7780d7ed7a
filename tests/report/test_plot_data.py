"""The data behind each plot (the page's CSV links) and the global wavelet spectrum plot."""

import base64
import csv
import io
import re

import numpy as np
import pytest

from service.report.html import report_page
from service.report.plots import PLOTS, global_wavelet_spectrum, plot_tables, wavelet_spectra
from service.tables import to_csv


def test_every_plot_with_data_has_its_table(report_doc):
    tables = plot_tables(report_doc)
    drawn = {name for name, (_title, fn) in PLOTS.items() if fn(report_doc) is not None}
    assert drawn == set(tables)
    for name, (columns, rows) in tables.items():
        assert rows and all(row.get(columns[0]) is not None for row in rows), name
        assert to_csv(rows, columns).count("\n") == len(rows) + 1, name


def test_tables_hold_the_plotted_values(report_doc):
    tables = plot_tables(report_doc)
    _, rows = tables["impact_histogram"]
    assert [r["impact_g"] for r in rows if r["source"] == "measured"] == report_doc["plot_data"]["measured_impact_g"]
    _, rows = tables["aligned_histories"]
    aligned = report_doc["plot_data"]["aligned"]
    assert [r["time_s"] for r in rows] == aligned["time_s"]
    assert [r["worn_g"] for r in rows] == aligned["worn_g"]
    columns, rows = tables["indicator_trends"]
    assert columns[0] == "day" and [r["day"] for r in rows] == [d["day"] for d in report_doc["per_day"]]


def test_global_wavelet_spectrum_peaks_where_the_histories_ring(report_doc):
    # the fixture's measured and worn histories ring at 300 Hz, the designed one at 320 Hz
    gws = wavelet_spectra(report_doc)
    f = np.asarray(gws["frequency_hz"])
    for name, ring_hz in (("measured", 300.0), ("worn", 300.0), ("designed", 320.0)):
        peak = f[int(np.argmax(gws[name]))]
        assert peak == pytest.approx(ring_hz, rel=0.1), name
    # power scales with amplitude squared: the measured pulse is 216/95 times the designed one
    ratio = max(gws["measured"]) / max(gws["designed"])
    assert ratio == pytest.approx((216 / 95) ** 2, rel=0.25)
    assert global_wavelet_spectrum(report_doc).lstrip().startswith("<?xml")


def test_no_spectrum_without_simulated_histories(report_doc):
    doc = dict(report_doc, plot_data={**report_doc["plot_data"],
                                      "aligned": {k: v for k, v in report_doc["plot_data"]["aligned"].items()
                                                  if k not in ("designed_g", "worn_g")}})
    assert wavelet_spectra(doc) is None and global_wavelet_spectrum(doc) is None
    assert "global_wavelet_spectrum" not in plot_tables(doc)


def test_report_page_links_each_plots_data_as_csv(report_doc):
    page = report_page(report_doc)
    links = re.findall(r'<a class="plot-data" download="([^"]+)"\s+href="data:text/csv;base64,([^"]+)"', page)
    tables = plot_tables(report_doc)
    assert sorted(name for name, _ in links) == sorted(f"XO-TEST-1-{name}.csv" for name in tables)
    by_name = {name: base64.b64decode(data).decode() for name, data in links}
    rows = list(csv.DictReader(io.StringIO(by_name["XO-TEST-1-aligned_histories.csv"])))
    assert [float(r["time_s"]) for r in rows] == report_doc["plot_data"]["aligned"]["time_s"]
    assert 'id="plot-global_wavelet_spectrum"' in page


def test_report_page_escapes_what_the_document_says(report_doc):
    page = report_page(dict(report_doc, decided_by=["<script>alert(1)</script> & more"]))
    assert "<script>alert(1)" not in page and "&lt;script&gt;alert(1)&lt;/script&gt; &amp; more" in page
