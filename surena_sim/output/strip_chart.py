"""The strip chart drawn beside the robot in ``video.mp4``: CP, CoP and CMP along the push direction.

Each series is the point's offset from the support centre (the CP reference) projected on the horizontal
direction of the first push (``+x`` without one), against time over the whole run; the support's extent
along that direction is a yellow band, push windows are magenta bands, and a white cursor marks the frame's
time. The lines grow up to the cursor. When the CMP leaves the band while the CoP stays in it, the hip
strategy is at work. Drawn with Pillow (no display, no matplotlib per frame): the static parts once, the
lines per frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

SERIES_COLORS = {"cp": (242, 26, 26), "cop": (40, 100, 255), "cmp": (26, 217, 51)}
"""Line colour per series (the marker colours of the video), RGB 0-255."""
SERIES_LABELS = {"cp": "CP", "cop": "CoP", "cmp": "CMP"}
BACKGROUND = (24, 24, 28)
SUPPORT_BAND = (165, 140, 20)
PUSH_BAND = (80, 20, 80)
AXIS = (150, 150, 150)
SMOOTH_S = 0.025
"""The measured CoP and CMP are drawn as centred moving means over this window, in [s] (on a line or point
contact they chatter at the control rate; the CP, from the CoM state, is drawn as it is)."""
MIN_HALF_RANGE_M = 0.1
"""The chart's vertical half-range is at least this, in [m]."""
MAX_HALF_RANGE_M = 1.0
"""... and at most this (a fall's CP runs off the chart rather than squashing the recovery), in [m]."""


def push_direction(pushes: Sequence[Any]) -> np.ndarray:
    """Return the first horizontal push direction, a unit vector of shape ``(2,)`` (``+x`` if none)."""
    for push in pushes:
        f = np.asarray(push.force, dtype=float)[:2]
        n = float(np.hypot(f[0], f[1]))
        if n > 1e-9:
            return f / n
    return np.array([1.0, 0.0])


def moving_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving mean over ``window`` samples, ignoring NaN (NaN where a window holds none).

    Args:
        values: shape ``(n,)``.
        window: samples per window (>= 1; an even one is centred half a sample late).

    """
    v = np.asarray(values, dtype=float)
    if window <= 1 or v.size == 0:
        return v.copy()
    ok = np.isfinite(v)
    kernel = np.ones(int(window))
    total = np.convolve(np.where(ok, v, 0.0), kernel, mode="same")
    count = np.convolve(ok.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1.0), np.nan)


@dataclass(frozen=True)
class StripChart:
    """The data of the chart, along ``direction_in_world`` (see the module docstring).

    Attributes:
        time_s: sample times, shape ``(n,)`` in [s].
        series_m: ``"cp"``, ``"cop"``, ``"cmp"`` -> offset from the support centre along the direction,
            shape ``(n,)`` in [m].
        support_lo_m, support_hi_m: the support's extent along the direction, shape ``(n,)`` in [m].
        direction_in_world: unit horizontal direction, shape ``(2,)``.
        push_windows_s: ``(start, end)`` of each push, in [s].
        duration_s: the chart's time axis ends here, in [s].

    """

    time_s: np.ndarray
    series_m: dict[str, np.ndarray]
    support_lo_m: np.ndarray
    support_hi_m: np.ndarray
    direction_in_world: np.ndarray
    push_windows_s: tuple[tuple[float, float], ...]
    duration_s: float

    @classmethod
    def from_run(
        cls,
        trace: dict[str, np.ndarray],
        supports: Sequence[Any],
        support_index: np.ndarray,
        pushes: Sequence[Any],
        duration_s: float,
    ) -> StripChart:
        """Build the chart of a run from its trace columns, support polygons and pushes."""
        u = push_direction(pushes)
        idx = np.asarray(support_index, dtype=int)
        centres = np.array([np.asarray(p.center_in_world, dtype=float)[:2] for p in supports]).reshape(-1, 2)
        extents = []
        for poly, c in zip(supports, centres, strict=True):
            along = (np.asarray(poly.vertices_in_world, dtype=float)[:, :2] - c) @ u
            extents.append((float(along.min()), float(along.max())))
        ext = np.array(extents, dtype=float).reshape(-1, 2)
        centre = centres[idx] if len(idx) else np.zeros((0, 2))
        series = {}
        time_s = np.asarray(trace["time_s"], dtype=float)
        dt = float(np.median(np.diff(time_s))) if time_s.size > 1 else 1.0
        for key in ("cp", "cop", "cmp"):
            xy = np.stack([trace[f"{key}_x_m"], trace[f"{key}_y_m"]], axis=1)
            along = (xy - centre) @ u
            series[key] = along if key == "cp" else moving_mean(along, max(1, round(SMOOTH_S / dt)))
        return cls(
            time_s=time_s,
            series_m=series,
            support_lo_m=ext[idx, 0] if len(idx) else np.zeros(0),
            support_hi_m=ext[idx, 1] if len(idx) else np.zeros(0),
            direction_in_world=u,
            push_windows_s=tuple((float(p.start), float(p.end)) for p in pushes),
            duration_s=float(duration_s),
        )

    @property
    def support_radius_m(self) -> float:
        """Largest finite |extent| of the support along the direction over the run, in [m]."""
        ext = np.abs(np.concatenate([self.support_lo_m, self.support_hi_m]))
        ext = ext[np.isfinite(ext)]
        return float(ext.max()) if ext.size else 0.0

    @property
    def direction_deg(self) -> float:
        """The direction as an angle from ``+x`` towards ``+y``, in [deg]."""
        return math.degrees(math.atan2(self.direction_in_world[1], self.direction_in_world[0]))

    def half_range_m(self) -> float:
        """Vertical half-range of the chart, in [m]: the largest finite |value|, with a margin, clipped."""
        values = [
            np.abs(v[np.isfinite(v)]) for v in (*self.series_m.values(), self.support_lo_m, self.support_hi_m)
        ]
        peak = max((float(v.max()) for v in values if v.size), default=0.0)
        return float(np.clip(1.15 * peak, MIN_HALF_RANGE_M, MAX_HALF_RANGE_M))


WINDOW_S = 3.0
"""Width of the chart's time window, in [s]; it scrolls so that the cursor sits at 2/3 of it."""
MAP_MIN_HALF_WIDTH_M = 0.1
"""The ground map shows at least this far around the support centre, in [m] (1100 px/m at 220 px wide);
more for a larger support (1.3 x its farthest vertex + 3 cm), so that the whole polygon shows."""


class SidePanelRenderer:
    """Draws the panel beside the robot: the strip chart (top) and a top-down ground map (bottom).

    The ground map is the support region seen from above, magnified (:data:`self._map_half`): the support
    outline (yellow), the CoP (blue), CMP (green) and CP (red) as dots, the CoM projection (white cross) and
    the push direction (magenta), so that points a few centimetres apart, hidden under the foot in the 3D
    view, are told apart.

    Args:
        chart: the chart data of the run.
        width, height: panel size, in pixels.

    """

    def __init__(self, chart: StripChart, width: int, height: int) -> None:
        from PIL import Image, ImageDraw, ImageFont

        self.chart, self.width, self.height = chart, int(width), int(height)
        size = max(10, self.width // 20)
        self._size = size
        try:
            self._font = ImageFont.load_default(size=size)
        except TypeError:  # Pillow < 10.1
            self._font = ImageFont.load_default()
        line_h = size + 3
        self._line_h = line_h
        map_side = min(self.width - 12, int(0.42 * self.height))
        left, right = 40, self.width - 6
        top = 2 * line_h + 6
        bottom = self.height - map_side - 4 * line_h - 8
        self._box = (left, top, right, max(top + 40, bottom))
        map_top = self._box[3] + 2 * line_h + 4
        mx0 = (self.width - map_side) // 2
        self._map = (mx0, map_top + line_h, mx0 + map_side, map_top + line_h + map_side)
        self._map_title_y = map_top
        self._half = chart.half_range_m()
        self._map_half = max(MAP_MIN_HALF_WIDTH_M, 1.3 * chart.support_radius_m + 0.03)
        base = Image.new("RGB", (self.width, self.height), BACKGROUND)
        pen = ImageDraw.Draw(base)
        y1 = self._box[3]
        title = f"along the push ({chart.direction_deg:.0f} deg) [m]"
        pen.text((4, 3), title, fill=(230, 230, 230), font=self._font)
        pen.text((4, 3 + line_h), f"CoP, CMP: {SMOOTH_S * 1000:.0f} ms means", fill=AXIS, font=self._font)
        for value in (-self._half, 0.0, self._half):
            label = f"{value:+.2f}" if value else "0"
            pen.text((2, self._y(value) - size // 2), label, fill=AXIS, font=self._font)
        legend = [("CP", SERIES_COLORS["cp"]), ("CoP", SERIES_COLORS["cop"]), ("CMP", SERIES_COLORS["cmp"])]
        lx = 4
        for label, color in legend:
            pen.text((lx, y1 + size // 2 + 3), label, fill=color, font=self._font)
            lx += int(pen.textlength(label + "  ", font=self._font))
        pen.text((lx, y1 + size // 2 + 3), "support", fill=(230, 200, 40), font=self._font)
        pen.text(
            (4, self._map_title_y),
            f"ground from above, +/-{self._map_half * 100:.0f} cm",
            fill=(230, 230, 230),
            font=self._font,
        )
        self._base = base

    # --- strip chart -------------------------------------------------------------------------------------

    def _window(self, time_s: float) -> tuple[float, float]:
        start = max(0.0, float(time_s) - 2.0 * WINDOW_S / 3.0)
        end = start + WINDOW_S
        t_last = max(self.chart.duration_s, float(self.chart.time_s[-1]) if self.chart.time_s.size else 0.0)
        if end > t_last and t_last > WINDOW_S:
            start, end = t_last - WINDOW_S, t_last
        return start, end

    def _xs(self, t: np.ndarray, window: tuple[float, float]) -> np.ndarray:
        x0, _, x1, _ = self._box
        return x0 + (x1 - x0) * (np.asarray(t, dtype=float) - window[0]) / (window[1] - window[0])

    def _y(self, value: Any) -> Any:
        _, y0, _, y1 = self._box
        v = np.clip(np.asarray(value, dtype=float), -self._half, self._half)
        return 0.5 * (y0 + y1) - 0.5 * (y1 - y0) * v / self._half

    def _draw_chart(self, pen: Any, time_s: float) -> None:
        c = self.chart
        x0, y0, x1, y1 = self._box
        window = self._window(time_s)
        for start, end in c.push_windows_s:
            if end >= window[0] and start <= window[1]:
                a, b = self._xs(np.array([start, end]), window).tolist()
                pen.rectangle((max(a, x0), y0, min(max(b, a + 2), x1), y1), fill=PUSH_BAND)
        t = c.time_s
        i0 = int(np.searchsorted(t, window[0], side="left"))
        i1 = int(np.searchsorted(t, min(time_s, window[1]), side="right"))
        step = max(1, (i1 - i0) // (2 * (x1 - x0)) if i1 > i0 else 1)
        rows = np.arange(i0, i1, step)
        if i1 > i0 and (not rows.size or rows[-1] != i1 - 1):
            rows = np.append(rows, i1 - 1)
        xs = self._xs(t[rows], window)
        if rows.size:  # the support's extent along the direction, as a band (3 px for a point)
            lo, hi = self._y(c.support_hi_m[rows]), self._y(c.support_lo_m[rows])
            mid = 0.5 * (lo + hi)
            lo, hi = np.minimum(lo, mid - 1.5), np.maximum(hi, mid + 1.5)
            ok = np.isfinite(lo) & np.isfinite(hi)
            if ok.any():
                top = list(zip(xs[ok].tolist(), lo[ok].tolist(), strict=True))
                bottom = list(zip(xs[ok][::-1].tolist(), hi[ok][::-1].tolist(), strict=True))
                if len(top) >= 2:
                    pen.polygon(top + bottom, fill=SUPPORT_BAND)
        pen.rectangle((x0, y0, x1, y1), outline=AXIS)
        pen.line((x0, float(self._y(0.0)), x1, float(self._y(0.0))), fill=(70, 70, 70))
        for key in ("cop", "cmp", "cp"):
            ys = self._y(c.series_m[key][rows]) if rows.size else np.zeros(0)
            ok = np.isfinite(ys)
            pts = list(zip(xs[ok].tolist(), ys[ok].tolist(), strict=True))
            if len(pts) >= 2:
                pen.line(pts, fill=SERIES_COLORS[key], width=2)
            if pts:
                x, y = pts[-1]
                pen.ellipse((x - 3, y - 3, x + 3, y + 3), fill=SERIES_COLORS[key])
        xc = float(self._xs(np.array([time_s]), window)[0])
        pen.line((xc, y0, xc, y1), fill=(235, 235, 235), width=1)
        pen.text((x0 + 2, y1 - self._line_h), f"{window[0]:.1f} s", fill=AXIS, font=self._font)
        label = f"{window[1]:.1f} s"
        pen.text(
            (x1 - pen.textlength(label, font=self._font) - 2, y1 - self._line_h),
            label,
            fill=AXIS,
            font=self._font,
        )

    # --- ground map --------------------------------------------------------------------------------------

    def _draw_map(self, pen: Any, overlay: Any) -> None:
        mx0, my0, mx1, my1 = self._map
        pen.rectangle((mx0, my0, mx1, my1), fill=(40, 40, 46), outline=AXIS)
        if overlay is None:
            return
        verts = np.asarray(overlay.support_vertices_in_world, dtype=float)[:, :2]
        centre = verts.mean(axis=0)
        scale = (mx1 - mx0) / (2.0 * self._map_half)

        def px(p: Any) -> tuple[float, float]:
            d = np.clip(np.asarray(p, dtype=float)[:2] - centre, -self._map_half, self._map_half)
            return (0.5 * (mx0 + mx1) + scale * d[0], 0.5 * (my0 + my1) - scale * d[1])  # +x right, +y up

        u = self.chart.direction_in_world
        a = px(centre - 0.8 * self._map_half * u)
        b = px(centre + 0.8 * self._map_half * u)
        pen.line([a, b], fill=(120, 40, 120), width=1)
        pen.polygon(self._arrow_head(a, b), fill=(120, 40, 120))
        com = np.asarray(overlay.com_in_world, dtype=float)
        if np.all(np.isfinite(com[:2])):
            x, y = px(com)
            pen.line((x - 6, y - 6, x + 6, y + 6), fill=(255, 255, 255), width=2)
            pen.line((x - 6, y + 6, x + 6, y - 6), fill=(255, 255, 255), width=2)
        for key, radius in (("cop", 7), ("cmp", 5), ("cp", 4)):
            point = np.asarray(getattr(overlay, f"{key}_in_world"), dtype=float)
            if np.all(np.isfinite(point[:2])):
                x, y = px(point)
                pen.ellipse((x - radius, y - radius, x + radius, y + radius), fill=SERIES_COLORS[key])
        yellow = (250, 215, 0)
        if len(verts) == 1:
            x, y = px(verts[0])
            pen.ellipse((x - 10, y - 10, x + 10, y + 10), outline=yellow, width=2)
        elif len(verts) == 2:
            pen.line([px(verts[0]), px(verts[1])], fill=yellow, width=3)
        else:
            pts = [px(v) for v in verts]
            pen.line([*pts, pts[0]], fill=yellow, width=2)

    @staticmethod
    def _arrow_head(a: tuple[float, float], b: tuple[float, float]) -> list[tuple[float, float]]:
        d = np.subtract(b, a)
        n = float(np.hypot(*d)) or 1.0
        d = d / n
        side = np.array([-d[1], d[0]])
        tip = np.asarray(b)
        return [tuple(tip), tuple(tip - 8 * d + 4 * side), tuple(tip - 8 * d - 4 * side)]

    def render(self, time_s: float, overlay: Any = None) -> np.ndarray:
        """Return the panel at ``time_s`` (``overlay``: the frame's points), shape ``(height, width, 3)``."""
        from PIL import ImageDraw

        image = self._base.copy()
        pen = ImageDraw.Draw(image)
        self._draw_chart(pen, float(time_s))
        self._draw_map(pen, overlay)
        return np.asarray(image)
