"""The text panel drawn on a frame: scenario and clock, rudder command and executed angle
with a gauge, heading and yaw rate, the current target, the reward, in a sea the wind
(with its gust now), the current at the own ship and the sea state
(:func:`smass_mj.render.sea.overlay_lines`); and the episode's outcome on its last
frames. Only the small panel goes through Pillow, so the cost is a fraction of a
render."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from smass_mj.render.sea import overlay_lines

if TYPE_CHECKING:
    from smass_mj.engine import Engine

PANEL_LINES = 5  # text lines in the panel, before the sea's
_FONT_PATH = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSansMono.ttf"


def status(engine: Engine, i: int) -> str:
    """COLLISION, SUCCESS, TIME LIMIT or empty while env i's episode runs."""
    s = engine.state
    if s.episode.collision[i]:
        return "COLLISION"
    if s.episode.success[i]:
        return "SUCCESS"
    if s.episode.time[i] >= s.layout.time_limit[i] - 1e-9:
        return "TIME LIMIT"
    return ""


class Overlay:
    """The panel for frames of ``width`` x ``height`` px (its font scales with height),
    with room for ``extra_lines`` lines on the sea."""

    def __init__(self, width: int, height: int, extra_lines: int = 0) -> None:
        self.width, self.height = width, height
        size = max(10, round(height / 34))
        self.font = ImageFont.truetype(str(_FONT_PATH), size)
        self.big_font = ImageFont.truetype(str(_FONT_PATH), 2 * size)
        self.line_height, self.pad = self.font.size + 3, 6
        self.gauge_height = max(6, self.font.size // 2)
        self.lines_shown = PANEL_LINES + extra_lines
        self.panel_height = min(height, 2 * self.pad + self.line_height * self.lines_shown
                                + self.gauge_height + 4)

    def lines(self, engine: Engine, i: int, last_reward: float) -> list[str]:
        s, sc = engine.state, engine.scenarios[i]
        n_t = int(s.layout.n_targets[i])
        k = min(int(s.goals.target_index[i]), n_t)
        cmd, exe = math.degrees(s.own.rudder_command[i]), math.degrees(s.own.rudder[i])
        return [
            f"{sc.name if sc else ''}  t {s.episode.time[i]:6.1f} / "
            f"{s.layout.time_limit[i]:.0f} s",
            f"rudder cmd {cmd:+5.1f}  exec {exe:+5.1f} deg",
            f"heading {math.degrees(s.own.heading[i]) % 360:5.1f} deg  "
            f"r {math.degrees(s.own.yaw_rate[i]):+6.1f} deg/s",
            (f"target {k + 1}/{n_t}  d {s.goals.distance[i]:5.2f} u  "
             f"brg {math.degrees(s.goals.bearing[i]):+6.1f}"
             if k < n_t else f"targets {n_t}/{n_t} reached"),
            f"reward {last_reward:+8.3f}  return {s.episode.episode_return[i]:+9.2f}",
        ] + overlay_lines(engine, i)[:self.lines_shown - PANEL_LINES]

    def draw(self, img: np.ndarray, engine: Engine, i: int, last_reward: float) -> np.ndarray:
        """Draw the panel, the rudder gauge and the episode outcome of env i on ``img``."""
        lines = self.lines(engine, i, last_reward)
        font, pad, line_h, gauge_h = self.font, self.pad, self.line_height, self.gauge_height
        box_h = self.panel_height
        box_w = min(self.width, int(font.getlength(max(lines, key=len))) + 2 * pad)
        region = img[:box_h, :box_w]
        region //= 3  # darken the panel's background
        panel = Image.fromarray(region)
        draw = ImageDraw.Draw(panel)
        for j, text in enumerate(lines):
            draw.text((pad, pad + j * line_h), text, font=font, fill=(240, 240, 240))
        # rudder gauge: the executed angle as a bar, the command as a red tick, +-limit wide
        own = engine.state.own
        cmd, exe = math.degrees(own.rudder_command[i]), math.degrees(own.rudder[i])
        gy = pad + line_h * len(lines) + 2
        gx0, gx1 = pad, box_w - pad
        mid, half = (gx0 + gx1) / 2, (gx1 - gx0) / 2
        scale = half / math.degrees(engine.ship.rudder_limit)
        xe = mid + float(np.clip(exe * scale, -half, half))
        xc = mid + float(np.clip(cmd * scale, -half, half))
        draw.rectangle((gx0, gy, gx1, gy + gauge_h), outline=(150, 150, 150))
        draw.rectangle((min(mid, xe), gy + 1, max(mid, xe), gy + gauge_h - 1),
                       fill=(255, 200, 40))
        draw.line((mid, gy, mid, gy + gauge_h), fill=(200, 200, 200))
        draw.line((xc, gy - 2, xc, gy + gauge_h + 2), fill=(255, 80, 80), width=2)
        region[:] = np.asarray(panel)
        outcome = status(engine, i)
        if outcome:  # the episode's outcome, centred below the panel (last frames only)
            full = Image.fromarray(img)
            tw = self.big_font.getlength(outcome)
            ImageDraw.Draw(full).text(((self.width - tw) / 2, box_h + 8), outcome,
                                      font=self.big_font, fill=(255, 255, 255),
                                      stroke_width=2, stroke_fill=(0, 0, 0))
            img = np.asarray(full).copy()
        return img
