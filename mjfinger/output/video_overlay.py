"""What the video writes over the rendered picture, at the frame's size: the tendon
labels with their leader lines, the force colour bar, and the wrapped lines of text.

The labels stand at the tendons' own insertions: where a tendon leaves its last
crossing that no other tendon shares (EC and EI where they join the hood, LU and UI
where they join the lateral bands), or its end when every crossing is shared (the
bands). Each label is placed, frame by frame, where it covers no other label, no text,
no bone and no other tendon's anchor, keeping the previous frame's place while it stays
clear, so that labels do not jump.
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

from mjfinger import TENDONS
from mjfinger.core.errors import UserError

VIDEO_SIZES = {"640x480": (640, 480), "1280x720": (1280, 720)}
BASE_HEIGHT = 480  # the text and the marks are sized for this height and scaled with it
TEXT_PX = 12  # text height at BASE_HEIGHT [px]
LABEL_PX = 12
TEXT_RGB, NOTE_RGB, LEADER_RGB = (20, 20, 20), (60, 60, 60), (70, 70, 70)
LABEL_RADII_PX = (18, 30, 46, 66, 92)  # leader lengths tried, shortest first (at BASE_HEIGHT)
LABEL_DIRECTIONS = 16
TEXT_GROUND = 0.6  # how far the ground under the text is whitened
CLEARANCE_PX = 3  # between a label and anything it must not cover (at BASE_HEIGHT)


@dataclasses.dataclass(frozen=True)
class VideoStyle:
    """How a video is drawn: its size [px] and the top of its force colour scale [N]
    (None: the run's largest force, said on screen)."""

    width: int = 640
    height: int = 480
    colour_max_N: float | None = None

    @property
    def scale(self) -> float:
        """Size of the text and the marks relative to the 480-line frame they were drawn for."""
        return self.height / BASE_HEIGHT

    def px(self, base_px: float) -> int:
        """A length given at BASE_HEIGHT [px], at this frame's size [px]."""
        return max(1, int(round(base_px * self.scale)))

    def font(self, base_px: int = TEXT_PX):
        """The text font (PIL's own FreeType font) at `base_px` scaled to the frame."""
        return _font(self.px(base_px))


@functools.lru_cache(maxsize=8)
def _font(size_px: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size_px)


def parse_video_size(text: str, option: str = "--size") -> tuple[int, int]:
    """(width, height) [px] of a size named WIDTHxHEIGHT among VIDEO_SIZES (UserError otherwise)."""
    key = str(text).strip().lower()
    if key not in VIDEO_SIZES:
        raise UserError(f"{option} {text}: expected one of {', '.join(VIDEO_SIZES)}")
    return VIDEO_SIZES[key]


def parse_colour_max(text: str, option: str = "--colour-max") -> float:
    """The fixed top of the force colour scale [N]: a finite number > 0 (UserError otherwise)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise UserError(f"{option} {text}: expected a force in N, a number > 0") from None
    if not np.isfinite(value) or value <= 0:
        raise UserError(f"{option} {text}: expected a force in N, a finite number > 0")
    return value


def wrap_text(text: str, font, width_px: float) -> list[str]:
    """`text` broken at spaces into lines no wider than width_px in `font`."""
    lines, line = [], ""
    for word in text.split(" "):
        trial = f"{line} {word}" if line else word
        if line and font.getlength(trial) > width_px:
            lines.append(line)
            line = word
        else:
            line = trial
    return [*lines, line] if line else lines


def draw_lines(img, lines: list[str], xy: tuple[int, int], style: VideoStyle, fill, *, upward: bool = False) -> list:
    """Draw lines of text on a PIL image from xy (the top-left of the first line, or with
    `upward` the bottom-left of the last), wrapped to the frame, on a pale ground that
    keeps them legible over the scene; returns their boxes (x0, y0, x1, y1)."""
    from PIL import Image, ImageDraw

    draw = ImageDraw.Draw(img)
    font, step = style.font(), style.px(TEXT_PX + 3)
    wrapped = [w for line in lines for w in wrap_text(line, font, style.width - xy[0] - style.px(70))]
    y0 = xy[1] - step * len(wrapped) if upward else xy[1]
    boxes = [draw.textbbox((xy[0], y0 + i * step), line, font=font) for i, line in enumerate(wrapped)]
    if boxes:
        g = style.px(2)
        ground = (max(min(b[0] for b in boxes) - g, 0), max(min(b[1] for b in boxes) - g, 0),
                  min(max(b[2] for b in boxes) + g, img.width), min(max(b[3] for b in boxes) + g, img.height))
        region = img.crop(ground)
        img.paste(Image.blend(region, Image.new(region.mode, region.size, (255, 255, 255)), TEXT_GROUND), ground[:2])
    for i, line in enumerate(wrapped):
        draw.text((xy[0], y0 + i * step), line, fill=fill, font=font)
    return boxes


def colour_bar(draw, style: VideoStyle, F_ref: float, colour_of, *, fixed: bool) -> tuple:
    """A vertical colour bar in N at the right edge; returns its box (x0, y0, x1, y1).
    colour_of(s) gives the RGBA of force fraction s in [0, 1]."""
    font = style.font()
    w, h = style.px(14), style.px(180)
    x0, y0 = style.width - style.px(46), style.px(40)
    for i in range(h):
        r, g, b, _ = colour_of(np.array(1.0 - i / (h - 1)))
        draw.line([(x0, y0 + i), (x0 + w, y0 + i)], fill=(int(255 * r), int(255 * g), int(255 * b)))
    draw.rectangle([x0, y0, x0 + w, y0 + h], outline=(60, 60, 60))
    for frac in (0.0, 0.5, 1.0):
        y = y0 + (1 - frac) * (h - 1)
        draw.line([(x0 - style.px(3), y), (x0, y)], fill=(60, 60, 60))
        above = "+" if fixed and frac == 1.0 else ""  # a fixed scale draws what lies above it at its top
        draw.text((x0 - style.px(4), y), f"{frac * F_ref:.1f}{above}", fill=(40, 40, 40), font=font, anchor="rm")
    draw.text((x0 + w, y0 - style.px(6)), "F [N]", fill=(40, 40, 40), font=font, anchor="rb")
    return (x0 - style.px(48), y0 - style.px(22), style.width, y0 + h + style.px(8))


# --- where the tendon labels go -------------------------------------------------------

def label_sites(model: mujoco.MjModel) -> dict[str, int]:
    """tendon name -> the site its label points at: the end of the tendon's last crossing
    that no other tendon shares, or its last site when every crossing is shared. Read
    from the model's own paths, so a transferred tendon is labelled on its new route."""
    sites = {}
    for name in TENDONS:
        t = model.tendon(name).id
        sites[name] = [int(model.wrap_objid[k]) for k in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t])
                       if model.wrap_type[k] == mujoco.mjtWrap.mjWRAP_SITE]
    used: dict[int, int] = {}
    for path in sites.values():
        for s in set(path):
            used[s] = used.get(s, 0) + 1
    return {name: next((s for s in reversed(path) if used[s] == 1), path[-1]) for name, path in sites.items()}


def project(model: mujoco.MjModel, data: mujoco.MjData, camera: int, points: np.ndarray,
            style: VideoStyle) -> np.ndarray:
    """Pixel positions (n, 2) [px, x right, y down] of world points (n, 3) [m] in the
    picture of `camera` (its vertical field of view cam_fovy), after mj_camlight."""
    R = data.cam_xmat[camera].reshape(3, 3)
    p = (np.atleast_2d(points) - data.cam_xpos[camera]) @ R  # camera frame: it looks along -z
    f = 0.5 * style.height / np.tan(np.radians(model.cam_fovy[camera]) / 2)
    depth = np.maximum(-p[:, 2], 1e-6)
    return np.column_stack([0.5 * style.width + f * p[:, 0] / depth, 0.5 * style.height - f * p[:, 1] / depth])


def bone_segments(model: mujoco.MjModel, data: mujoco.MjData, camera: int, style: VideoStyle) -> list:
    """The drawn bones as projected segments [(p0, p1, radius_px)]: every capsule geom of
    the visible groups 0-2."""
    R = data.cam_xmat[camera].reshape(3, 3)
    f = 0.5 * style.height / np.tan(np.radians(model.cam_fovy[camera]) / 2)
    segments = []
    for g in range(model.ngeom):
        if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE or model.geom_group[g] > 2 or model.geom_rgba[g][3] == 0:
            continue
        axis = data.geom_xmat[g].reshape(3, 3)[:, 2] * model.geom_size[g][1]
        ends = project(model, data, camera, np.array([data.geom_xpos[g] - axis, data.geom_xpos[g] + axis]), style)
        depth = max(float(-((data.geom_xpos[g] - data.cam_xpos[camera]) @ R)[2]), 1e-6)
        segments.append((ends[0], ends[1], f * model.geom_size[g][0] / depth))
    return segments


def _box_point_distance(box, p) -> float:
    dx = max(box[0] - p[0], 0.0, p[0] - box[2])
    dy = max(box[1] - p[1], 0.0, p[1] - box[3])
    return float(np.hypot(dx, dy))


def _box_segment_distance(box, p0, p1) -> float:
    """Distance [px] from a box to a segment (sampled at 1/16ths: labels are larger than that)."""
    return min(_box_point_distance(box, p0 + s * (p1 - p0)) for s in np.linspace(0.0, 1.0, 17))


def _overlaps(a, b, pad: float) -> bool:
    return a[0] - pad < b[2] and b[0] - pad < a[2] and a[1] - pad < b[3] and b[1] - pad < a[3]


class LabelLayout:
    """Places the tendon labels frame by frame (see the module docstring). `previous`
    holds each label's offset from its anchor [px] in the last frame."""

    def __init__(self, style: VideoStyle):
        self.style = style
        self.previous: dict[str, np.ndarray] = {}

    def _candidates(self, name: str, anchor: np.ndarray, segments: list) -> list[np.ndarray]:
        """Offsets [px] to try: the last frame's first, then away from the nearest bone first."""
        away = np.array([0.0, -1.0])
        if segments:
            def nearest(seg):
                p0, p1, _ = seg
                d = p1 - p0
                s = np.clip(((anchor - p0) @ d) / max(d @ d, 1e-9), 0.0, 1.0)
                return p0 + s * d
            closest = min((nearest(seg) for seg in segments), key=lambda c: np.linalg.norm(anchor - c))
            if np.linalg.norm(anchor - closest) > 1e-6:
                away = (anchor - closest) / np.linalg.norm(anchor - closest)
        angles = 2 * np.pi * np.arange(LABEL_DIRECTIONS) / LABEL_DIRECTIONS
        dirs = sorted((np.array([np.cos(a), np.sin(a)]) for a in angles), key=lambda u: -float(u @ away))
        out = [self.previous[name]] if name in self.previous else []
        return out + [self.style.px(r) * u for r in LABEL_RADII_PX for u in dirs]

    def place(self, draw, anchors: dict[str, np.ndarray], segments: list, reserved: list) -> dict[str, tuple]:
        """name -> the label's box (x0, y0, x1, y1) [px], for labels whose anchor is in the
        picture; `reserved` boxes (the text, the colour bar) are kept clear."""
        font, pad = self.style.font(LABEL_PX), self.style.px(CLEARANCE_PX)
        w, h = self.style.width, self.style.height
        placed: dict[str, tuple] = {}
        for name, anchor in anchors.items():
            if not (0 <= anchor[0] < w and 0 <= anchor[1] < h):
                continue
            x0, y0, x1, y1 = draw.textbbox((0, 0), name, font=font)
            half = np.array([(x1 - x0) / 2 + pad, (y1 - y0) / 2 + pad])
            others = [a for n, a in anchors.items() if n != name]
            best, best_cost = None, np.inf
            for offset in self._candidates(name, anchor, segments):
                u = offset / max(np.linalg.norm(offset), 1e-9)
                centre = anchor + offset + u * half  # the box's near edge at the leader's end
                box = (centre[0] - half[0], centre[1] - half[1], centre[0] + half[0], centre[1] + half[1])
                if box[0] < 0 or box[1] < 0 or box[2] > w or box[3] > h:
                    continue
                cost = (sum(_overlaps(box, b, pad) for b in [*placed.values(), *reserved]) * 10
                        + sum(_box_segment_distance(box, p0, p1) < r + 2 * pad for p0, p1, r in segments)
                        + sum(_box_point_distance(box, a) < pad for a in others))
                if cost < best_cost:
                    best, best_cost = (box, offset), cost
                    if cost == 0:
                        break
            if best is not None:
                placed[name] = best[0]
                self.previous[name] = best[1]
        return placed


def draw_labels(draw, style: VideoStyle, anchors: dict[str, np.ndarray], boxes: dict[str, tuple]) -> None:
    """Each label in its box on a pale ground, with a leader line to a dot at its anchor."""
    font, pad = style.font(LABEL_PX), style.px(CLEARANCE_PX)
    for name, box in boxes.items():
        a = anchors[name]
        inner = (box[0] + pad, box[1] + pad, box[2] - pad, box[3] - pad)
        end = (min(max(a[0], inner[0]), inner[2]), min(max(a[1], inner[1]), inner[3]))
        draw.line([tuple(a), end], fill=LEADER_RGB, width=max(1, style.px(1)))
        r = style.px(2)
        draw.ellipse([a[0] - r, a[1] - r, a[0] + r, a[1] + r], fill=LEADER_RGB)
        draw.rectangle(inner, fill=(250, 250, 250), outline=(150, 150, 150))
        draw.text(((inner[0] + inner[2]) / 2, (inner[1] + inner[3]) / 2), name, fill=TEXT_RGB, font=font, anchor="mm")


def mp_link_turn(model: mujoco.MjModel) -> str | None:
    """The on-screen reason for the tendon route that turns back on the MP link most
    visibly (the Z across the proximal phalanx), or None when no route does.

    Both MP hinges turn about one centre, so each tendon's two MP crossings overlap on
    the link between the hinges: a route runs on past the first crossing's end and back
    to the second's start. That segment lies in one body, so no length and no moment arm
    depends on it; it shows as a Z where the second crossing's wrap is large, which a
    large Table-2 arm makes."""
    worst = None
    for name in TENDONS:
        t = model.tendon(name).id
        k = range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t])
        elems = [(int(model.wrap_type[i]), int(model.wrap_objid[i])) for i in k]
        for i in range(len(elems) - 2):
            (ta, a), (tb, b), (tc, c) = elems[i:i + 3]
            if not (ta == tb == mujoco.mjtWrap.mjWRAP_SITE and model.site_bodyid[a] == model.site_bodyid[b]):
                continue
            step = model.site_pos[b] - model.site_pos[a]
            if step[0] >= 0 or tc != mujoco.mjtWrap.mjWRAP_CYLINDER:
                continue
            if worst is None or abs(step[2]) > abs(worst[1][2]):
                worst = (name, step, float(model.geom_size[c][0]), mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, c))
    if worst is None or abs(worst[1][2]) < 0.003:  # under 3 mm sideways the turn folds onto itself, unseen
        return None
    name, step, radius, wrap = worst
    joint = wrap.split(".", 1)[1].rsplit("-", 1)[0]
    words = {"mp_flex": "MP flexion", "mp_add": "MP ab/adduction", "pip": "PIP", "dip": "DIP"}.get(joint, joint)
    return (f"{name}'s Z at the MP: a rigid link between its two MP crossings (no length or arm depends on it), "
            f"{1e3 * abs(step[2]):.0f} mm {'palmar' if step[2] < 0 else 'dorsal'}, where its {words} "
            f"wrap (radius {1e3 * radius:.1f} mm) gives its {1e3 * straight_arm(model, name, joint):.0f} mm arm, fitted to "
            f"Table 2")


def straight_arm(model: mujoco.MjModel, tendon: str, joint: str, h: float = 1e-6) -> float:
    """The moment arm -dL/dq [m] of `tendon` about `joint` at the straight finger (every
    angle 0), by a central difference of the tendon's length (error O(h^2), ~1e-12 m)."""
    d = mujoco.MjData(model)
    adr, t = model.jnt_qposadr[model.joint(joint).id], model.tendon(tendon).id
    lengths = []
    for dq in (h, -h):
        d.qpos[:] = model.qpos0
        d.qpos[adr] = dq
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        mujoco.mj_tendon(model, d)
        lengths.append(float(d.ten_length[t]))
    return -(lengths[0] - lengths[1]) / (2 * h)
