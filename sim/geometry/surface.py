"""The crossing running surface: cross-sections along x, shared by designed and measured crossings.

A :class:`CrossingSurface` is a list of cross-sections ``z(y)`` (polylines,
crossing frame of docs/spec/recording-format.md: ``x`` m from the TP, ``y`` mm from the
through-route gauge line, ``z`` mm up from the plain-rail top), exactly what a
crossing-profiles/1 document holds. Designed crossings are generated as such
sections (:mod:`sim.geometry.designed`), so every later part treats designed
and measured crossings alike.

Between sections the surface is interpolated linearly along ``x`` at fixed
``y`` (designed crossings are written with sections every 10 mm in the
crossing zone, so their own cubic-spline design is carried by the sections).

Each section is split into rail parts: where a section has a flangeway (a dip
at least :data:`FLANGEWAY_MIN_DEPTH_MM` deep between two higher surfaces), the
points up to the dip's bottom are the ``nose`` and the rest the ``wing``.
A section without a flangeway is the ``wing`` (the plain rail that becomes the
wing rail) unless it lies after the TP and starts on the through-route side of
the nose (first point at ``y`` < :data:`NOSE_ONLY_MAX_FIRST_Y_MM`), where it is
the ``nose`` (the rail beyond the heel, after the wing rail has ended).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from datetime import datetime
from functools import cached_property
from pathlib import Path

import numpy as np

from sim.exceptions import ProfileError

FORMAT = "crossing-profiles/1"
PARTS = ("wing", "nose")
FLANGEWAY_MIN_DEPTH_MM = 8.0
NOSE_ONLY_MAX_FIRST_Y_MM = 20.0
MIN_POINTS = 10
LAST_POINT_MIN_Y_MM = 60.0


@dataclass(frozen=True)
class Section:
    """One cross-section: ``x_m`` and the polyline ``y_mm``, ``z_mm`` (strictly increasing y)."""

    x_m: float
    y_mm: np.ndarray
    z_mm: np.ndarray


PLAIN_GAUGE_TOLERANCE_MM = 1.5


def _gauge_face_y(section: "Section", depth_mm: float = 14.0) -> float | None:
    """y where the section first rises through z = -depth_mm (its gauge face), mm."""
    above = np.flatnonzero(section.z_mm >= -depth_mm)
    if len(above) == 0 or above[0] == 0:
        return None if len(above) == 0 else float(section.y_mm[0])
    i = above[0]
    y0, y1 = section.y_mm[i - 1], section.y_mm[i]
    z0, z1 = section.z_mm[i - 1], section.z_mm[i]
    return float(y0 + (y1 - y0) * (-depth_mm - z0) / (z1 - z0))


def _split_index(z: np.ndarray) -> tuple[int | None, float]:
    """Index of the flangeway bottom (deepest dip between two higher surfaces) and its depth, mm."""
    if len(z) < 3:
        return None, 0.0
    left_max = np.maximum.accumulate(z)[:-2]
    right_max = np.maximum.accumulate(z[::-1])[::-1][2:]
    depth = np.minimum(left_max, right_max) - z[1:-1]
    i = int(np.argmax(depth))
    return i + 1, float(depth[i])


@dataclass
class CrossingSurface:
    """Crossing running surface as cross-sections (see module docstring for frame and rules).

    ``design`` holds the parameters of a designed crossing (None when read from
    a document); ``extra`` holds unknown keys of the document (kept, ignored).
    """

    sections: list[Section]
    crossing_id: str = "designed"
    kind: str = "designed"
    measured_at: str | None = None
    source: str = ""
    design: dict | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.sections) < 2:
            raise ProfileError(self.source or self.crossing_id, "at least two sections are required")

    # -- geometry -----------------------------------------------------------------
    @cached_property
    def x_m(self) -> np.ndarray:
        return np.array([s.x_m for s in self.sections], dtype=float)

    @cached_property
    def part_ranges(self) -> list[dict[str, tuple[int, int]]]:
        """Per section: part name -> (first, last) point index (inclusive)."""
        out = []
        for s in self.sections:
            n = len(s.y_mm)
            i, depth = _split_index(s.z_mm)
            if i is not None and depth >= FLANGEWAY_MIN_DEPTH_MM:
                out.append({"nose": (0, i), "wing": (i, n - 1)})
            elif s.x_m > 0 and s.y_mm[0] < NOSE_ONLY_MAX_FIRST_Y_MM:
                out.append({"nose": (0, n - 1)})
            else:
                out.append({"wing": (0, n - 1)})
        return out

    @cached_property
    def plain_rail_x_m(self) -> tuple[float, float]:
        """(a, b): the surface is plain rail for x <= a (before the wing rail leaves the gauge line) and x >= b.

        Before the crossing, a one-part section whose gauge face (14 mm below
        the top) lies within ``PLAIN_GAUGE_TOLERANCE_MM`` of y = 0 is plain
        rail; after it, every one-part section beyond the last section with a
        flangeway is (the wing rail has ended).
        """
        before = -math.inf
        for s, ranges in zip(self.sections, self.part_ranges):
            if len(ranges) != 1:
                break
            gauge_y = _gauge_face_y(s)
            if gauge_y is None or abs(gauge_y) > PLAIN_GAUGE_TOLERANCE_MM:
                break
            before = s.x_m
        two_part = [s.x_m for s, r in zip(self.sections, self.part_ranges) if len(r) == 2]
        after = math.inf
        if two_part:
            later = [s.x_m for s, r in zip(self.sections, self.part_ranges) if s.x_m > two_part[-1] and len(r) == 1]
            after = later[0] if later else math.inf
        return (before, after)

    def sample(self, y_grid_mm: np.ndarray) -> np.ndarray:
        """Every section's parts on ``y_grid_mm``: array (n_parts, n_sections, n_y), ``-inf`` where absent."""
        y = np.asarray(y_grid_mm, dtype=float)
        out = np.full((len(PARTS), len(self.sections), len(y)), -np.inf)
        for k, (s, ranges) in enumerate(zip(self.sections, self.part_ranges)):
            for p, part in enumerate(PARTS):
                if part not in ranges:
                    continue
                a, b = ranges[part]
                ys, zs = s.y_mm[a : b + 1], s.z_mm[a : b + 1]
                inside = (y >= ys[0]) & (y <= ys[-1])
                out[p, k, inside] = np.interp(y[inside], ys, zs)
        return out

    def surface_on_grid(self, x_m: np.ndarray, y_grid_mm: np.ndarray) -> np.ndarray:
        """Parts interpolated (linear in x) at ``x_m`` on ``y_grid_mm``: (n_parts, n_x, n_y), ``-inf`` absent.

        Outside the sections' x range the end sections are used. A part that is
        absent at either neighbouring section is absent between them.
        """
        sampled = self.sample(y_grid_mm)
        x = np.clip(np.asarray(x_m, dtype=float), self.x_m[0], self.x_m[-1])
        k = np.clip(np.searchsorted(self.x_m, x) - 1, 0, len(self.x_m) - 2)
        w = ((x - self.x_m[k]) / (self.x_m[k + 1] - self.x_m[k]))[None, :, None]
        lo, hi = sampled[:, k, :], sampled[:, k + 1, :]
        with np.errstate(invalid="ignore"):
            out = (1 - w) * lo + w * hi
        out[~(np.isfinite(lo) & np.isfinite(hi))] = -np.inf
        # Exactly on a section, take that section even if its neighbour lacks the part.
        on_lo = (w[0, :, 0] == 0.0)
        out[:, on_lo, :] = lo[:, on_lo, :]
        return out

    def z_mm(self, x_m: float, y_mm, part: str | None = None) -> np.ndarray:
        """Surface height at one ``x_m``, NaN where there is no surface.

        With ``part`` ("wing"/"nose") only that part, as the contact search sees
        it; without, the whole cross-section (the sections' full polylines
        interpolated along x), as a profile measurement would see it.
        """
        y = np.atleast_1d(np.asarray(y_mm, dtype=float))
        if part:
            z = self.surface_on_grid(np.array([x_m]), y)[PARTS.index(part), 0, :]
        else:
            z = self.full_surface_on_grid(np.array([x_m]), y)[0]
        return np.where(np.isfinite(z), z, np.nan)

    def full_surface_on_grid(self, x_m: np.ndarray, y_grid_mm: np.ndarray) -> np.ndarray:
        """The whole cross-sections (no part split) at ``x_m`` on ``y_grid_mm``: (n_x, n_y), NaN outside."""
        y = np.asarray(y_grid_mm, dtype=float)
        full = np.full((len(self.sections), len(y)), np.nan)
        for k, s in enumerate(self.sections):
            inside = (y >= s.y_mm[0]) & (y <= s.y_mm[-1])
            full[k, inside] = np.interp(y[inside], s.y_mm, s.z_mm)
        x = np.clip(np.asarray(x_m, dtype=float), self.x_m[0], self.x_m[-1])
        k = np.clip(np.searchsorted(self.x_m, x) - 1, 0, len(self.x_m) - 2)
        w = ((x - self.x_m[k]) / (self.x_m[k + 1] - self.x_m[k]))[:, None]
        lo, hi = full[k], full[k + 1]
        out = np.where(np.isnan(lo), hi, np.where(np.isnan(hi), lo, (1 - w) * lo + w * hi))
        return np.where(w == 0.0, np.where(np.isnan(lo), out, lo), out)

    # -- identity and export ------------------------------------------------------
    @cached_property
    def geometry_hash(self) -> str:
        """SHA-256 of the section coordinates (rounded to 1e-6 mm), the geometry's identity."""
        h = hashlib.sha256()
        for s in self.sections:
            h.update(np.round(np.array([s.x_m * 1e3]), 6).tobytes())
            h.update(np.round(s.y_mm, 6).tobytes())
            h.update(np.round(s.z_mm, 6).tobytes())
        return h.hexdigest()

    def to_profiles_document(self, crossing_id: str | None = None, *, measured_at: str | None = None,
                             decimals: int = 6) -> dict:
        """The surface as a crossing-profiles/1 document (kind ``designed`` unless it was measured)."""
        doc = {
            "format": FORMAT,
            "crossing_id": crossing_id or self.crossing_id,
            "kind": self.kind,
        }
        at = measured_at or self.measured_at
        if at:
            doc["measured_at"] = at
        if self.design:
            doc["design"] = self.design
        for key, value in self.extra.items():
            doc.setdefault(key, value)
        doc["sections"] = [
            {
                "x_m": round(float(s.x_m), 6),
                "points_mm": np.round(np.column_stack([s.y_mm, s.z_mm]), decimals).tolist(),
            }
            for s in self.sections
        ]
        return doc


def _fail(source: str, rule: str, section: int | None = None, point: int | None = None):
    raise ProfileError(source, rule, section, point)


def surface_from_document(doc: dict, source: str = "<document>") -> CrossingSurface:
    """Validate a crossing-profiles/1 document (docs/spec/profile-format.md rules 1-5) and build its surface.

    Raises :class:`sim.exceptions.ProfileError` naming the section and point
    (0-based indices) of the first violation.
    """
    if not isinstance(doc, dict):
        _fail(source, "the document must be a JSON object")
    if doc.get("format") != FORMAT:
        _fail(source, f"'format' must be {FORMAT!r}, got {doc.get('format')!r}")
    kind = doc.get("kind")
    if kind not in ("measured", "designed"):
        _fail(source, f"rule 1: 'kind' must be 'measured' or 'designed', got {kind!r}")
    measured_at = doc.get("measured_at")
    if kind == "measured" and not measured_at:
        _fail(source, "rule 1: 'measured_at' (ISO 8601 UTC) is required for kind 'measured'")
    if measured_at is not None:
        try:
            datetime.fromisoformat(str(measured_at).replace("Z", "+00:00"))
        except ValueError:
            _fail(source, f"rule 1: 'measured_at' {measured_at!r} is not an ISO 8601 time")
    raw_sections = doc.get("sections")
    if not isinstance(raw_sections, list) or len(raw_sections) < 2:
        _fail(source, "rule 2: 'sections' must be a list of at least two sections")
    sections: list[Section] = []
    previous_x = -math.inf
    for i, raw in enumerate(raw_sections):
        if not isinstance(raw, dict) or "x_m" not in raw or "points_mm" not in raw:
            _fail(source, "a section needs 'x_m' and 'points_mm'", i)
        try:
            x = float(raw["x_m"])
        except (TypeError, ValueError):
            _fail(source, f"rule 5: 'x_m' {raw['x_m']!r} is not a number", i)
        if not math.isfinite(x):
            _fail(source, "rule 5: 'x_m' must be finite", i)
        if x <= previous_x:
            _fail(source, f"rule 2: sections must have strictly increasing x_m ({x} after {previous_x})", i)
        previous_x = x
        points = raw["points_mm"]
        if not isinstance(points, list) or len(points) < MIN_POINTS:
            _fail(source, f"rule 3: a section needs at least {MIN_POINTS} points", i)
        ys = np.empty(len(points))
        zs = np.empty(len(points))
        for j, point in enumerate(points):
            if not isinstance(point, (list, tuple)) or len(point) != 2:
                _fail(source, "a point must be [y_mm, z_mm]", i, j)
            try:
                ys[j], zs[j] = float(point[0]), float(point[1])
            except (TypeError, ValueError):
                _fail(source, f"rule 5: point {point!r} is not numeric", i, j)
            if not (math.isfinite(ys[j]) and math.isfinite(zs[j])):
                _fail(source, "rule 5: values must be finite", i, j)
            if j and ys[j] <= ys[j - 1]:
                _fail(source, f"rule 3: y must be strictly increasing ({ys[j]} after {ys[j - 1]})", i, j)
        if ys[-1] < LAST_POINT_MIN_Y_MM:
            _fail(source, f"rule 3: the last point must lie at y >= +{LAST_POINT_MIN_Y_MM:g} mm, got {ys[-1]}",
                  i, len(points) - 1)
        sections.append(Section(x_m=x, y_mm=ys, z_mm=zs))
    known = {"format", "crossing_id", "kind", "measured_at", "sections", "design"}
    extra = {k: v for k, v in doc.items() if k not in known}
    return CrossingSurface(
        sections=sections,
        crossing_id=str(doc.get("crossing_id", "")),
        kind=kind,
        measured_at=measured_at,
        source=str(source),
        design=doc.get("design"),
        extra=extra,
    )


def load_profiles(path_or_dict) -> CrossingSurface:
    """A crossing-profiles/1 document (path, JSON text or dict) -> validated :class:`CrossingSurface`."""
    if isinstance(path_or_dict, CrossingSurface):
        return path_or_dict
    if isinstance(path_or_dict, dict):
        return surface_from_document(path_or_dict)
    path = Path(path_or_dict)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ProfileError(str(path), f"cannot read the file: {exc.strerror or exc}") from exc
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProfileError(str(path), f"not valid JSON: {exc.msg} at line {exc.lineno}") from exc
    return surface_from_document(doc, source=str(path))
