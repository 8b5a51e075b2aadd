"""Pictures of the hexapod, kept apart from the dynamics: the paper's gait diagram as text, the
live terminal view, what an env renders in each mode, and a numpy top view."""

from __future__ import annotations

import shutil
import sys
from collections import deque
from collections.abc import Callable, Sequence

import numpy as np

from hexapod_envs import validation as check
from hexapod_envs.analysis.attractors import successors, trajectory
from hexapod_envs.model import HexapodModel
from hexapod_envs.morphology import STROKE
from hexapod_envs.zones import FOOT_BACK, FOOT_FRONT, Discretization


def gait_diagram(
    discretization: Discretization,
    names: Sequence[str],
    history: np.ndarray,
    *,
    odometer: float | None = None,
    fallen: np.ndarray | None = None,
) -> str:
    """Return the gait diagram of a trajectory: a row per leg, a column per time step, zone letters.

    Args:
        discretization: names the zones.
        names: the leg names, in agent order (one row each).
        history: ``[T, n_legs]`` zone indices; row ``t`` is the joint state at time ``t``.
        odometer: when given, a last line reads ``odometer <clicks> clicks``.
        fallen: ``[T]`` bool, ``fallen[t]`` = the step into column ``t`` fell; when any did, a
            ``fall`` row marks those columns with ``X``.
    """
    history = np.asarray(history)
    if history.ndim != 2 or history.shape[1] != len(names) or history.dtype.kind not in "iu":
        raise ValueError(
            f"history: expected an integer array [T, {len(names)}] of zone indices, got dtype "
            f"{history.dtype} and shape {history.shape}"
        )
    if fallen is not None and np.shape(fallen) != history.shape[:1]:
        raise ValueError(
            f"fallen: expected one flag per column ({history.shape[0]}), got shape "
            f"{np.shape(fallen)}"
        )
    if history.size and (history.min() < 0 or history.max() >= discretization.n_zones):
        raise ValueError(
            f"history: zone indices must be in [0, {discretization.n_zones}), got values from "
            f"{history.min()} to {history.max()}"
        )
    letters = np.array(list(discretization.names))[history.astype(np.int64)]  # [T, L]
    labels = list(names)
    rows = ["".join(letters[:, j]) for j in range(len(names))]
    if fallen is not None and np.any(fallen):
        labels.append("fall")
        rows.append("".join(np.where(np.asarray(fallen, dtype=bool), "X", ".")))
    width = max(len(label) for label in labels)
    lines = [f"{label:<{width}} {row}" for label, row in zip(labels, rows, strict=True)]
    if odometer is not None:
        lines.append(f"odometer {odometer:.1f} clicks")
    return "\n".join(lines)


def policy_gait(model: HexapodModel, policy: np.ndarray, init, steps: int) -> str:
    """Return the gait diagram of ``steps`` steps of a deterministic joint policy (``[S]`` joint
    actions, e.g. the DP optimum's or a controller's) from one initial condition ``init`` (a zone
    string or ``[n_legs]`` zone indices; no action failures), with its falls and odometer."""
    policy = check.index_array("policy", policy, (model.n_states,), model.n_joint_actions)
    steps = check.integer("steps", steps, 0)
    start = model.parse_init(init)
    if start is None:
        raise ValueError(f"init: expected one initial condition, got {init!r}")
    states = trajectory(successors(model, policy), model.encode_state(start), steps)
    zones = model.decode_state(states)
    _, strokes, fallen = model.step(zones[:-1], model.decode_action(policy[states[:-1]]))
    return gait_diagram(
        model.discretization,
        model.morphology.names,
        zones,
        odometer=float(model.clicks(strokes).sum()),
        fallen=np.concatenate([[False], fallen]),
    )


def terminal_columns(label_width: int) -> int:
    """How many diagram columns fit on one terminal line after a label of ``label_width``."""
    return max(8, shutil.get_terminal_size().columns - label_width - 1)


class LiveTerminal:
    """Prints text frames to stdout; on a terminal each frame overwrites the previous one."""

    def __init__(self) -> None:
        self._lines = 0

    def show(self, text: str) -> None:
        out = sys.stdout
        if self._lines and out.isatty():
            out.write(f"\x1b[{self._lines}F\x1b[J")  # cursor up to the frame's start, clear
        out.write(text + "\n")
        out.flush()
        self._lines = text.count("\n") + 1

    def detach(self) -> None:
        """Start the next frame below the current one (a new episode keeps the old diagram)."""
        self._lines = 0


DIAGRAM_COLUMNS = 1024
"""An env's gait diagram shows the latest steps of the episode, at most this many columns."""


class EpisodeRenderer:
    """What an env renders of its robot: the gait diagram of the episode's latest
    :data:`DIAGRAM_COLUMNS` joint states (``"ansi"``; ``"human"`` prints it live, as many columns
    as the terminal is wide) or a picture (``"rgb_array"``). It keeps only what it can draw.

    Args:
        model: the robot's model (names the legs and zones).
        render_mode: None, ``"ansi"``, ``"human"`` or ``"rgb_array"``.
        picture: makes the ``rgb_array`` drawing function at the first such render (the
            backend's: :class:`TopView` for the kinematic robots).
    """

    def __init__(
        self,
        model: HexapodModel,
        render_mode: str | None,
        picture: Callable[[], Callable[[np.ndarray, float, bool], np.ndarray]],
    ) -> None:
        self.model = model
        self.render_mode = render_mode
        self._history: deque[np.ndarray] = deque(maxlen=DIAGRAM_COLUMNS)  # joint zones
        self._falls: deque[bool] = deque(maxlen=DIAGRAM_COLUMNS)
        self._terminal = LiveTerminal() if render_mode == "human" else None
        self._make_picture = picture
        self._picture: Callable[[np.ndarray, float, bool], np.ndarray] | None = None

    def __getstate__(self) -> dict:
        """What a copy (``copy.deepcopy``, ``pickle``) keeps: all but the picture made, which
        may hold a GL context (the copy makes its own at its first ``rgb_array`` render)."""
        return {**self.__dict__, "_picture": None}

    def record(self, zones: np.ndarray, fallen: bool, reset: bool = False) -> None:
        """Note the robot's joint zones after a reset (``reset=True``) or a step."""
        if self.render_mode not in ("ansi", "human"):
            return
        if reset:
            self._history.clear()
            self._falls.clear()
            if self._terminal is not None:
                self._terminal.detach()
        self._history.append(np.array(zones))
        self._falls.append(bool(fallen))

    def render(self, zones: np.ndarray, odometer: float, fallen: bool) -> str | np.ndarray | None:
        """Return the frame of the current mode (``"human"`` prints it and returns None)."""
        if self.render_mode == "rgb_array":
            if self._picture is None:
                self._picture = self._make_picture()
            return self._picture(zones, odometer, fallen)
        names = self.model.morphology.names
        history, falls = np.array(self._history), np.array(self._falls)
        if self._terminal is not None:
            width = terminal_columns(max(len(label) for label in (*names, "fall")))
            history, falls = history[-width:], falls[-width:]
        text = gait_diagram(
            self.model.discretization, names, history, odometer=odometer, fallen=falls
        )
        if self._terminal is None:
            return text
        self._terminal.show(text)
        return None

    def close(self) -> None:
        """Detach the live terminal; close the picture if it has a ``close()`` (a renderer's
        resources); a later ``rgb_array`` render makes a new one."""
        if self._terminal is not None:
            self._terminal.detach()
        close_picture = getattr(self._picture, "close", None)
        if close_picture is not None:
            close_picture()
        self._picture = None


# A 3 x 5 pixel font: each glyph is 5 rows of 3 bits, written as 15 characters.
_GLYPHS = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111",
    "3": "111001111001111", "4": "101101111001001", "5": "111100111001111",
    "6": "111100111101111", "7": "111001010010010", "8": "111101111101111",
    "9": "111101111001111", ".": "000000000000010", "-": "000000111000000",
    " ": "000000000000000", "A": "010101111101101", "B": "110101110101110",
    "C": "011100100100011", "D": "110101101101110", "E": "111100110100111",
    "F": "111100110100100", "G": "011100101101011", "H": "101101111101101",
    "I": "111010010010111", "J": "001001001101010", "K": "101101110101101",
    "L": "100100100100111", "M": "101111111101101", "N": "110101101101101",
    "O": "010101101101010", "P": "110101110100100", "Q": "010101101110011",
    "R": "110101110101101", "S": "011100010001110", "T": "111010010010010",
    "U": "101101101101111", "V": "101101101101010", "W": "101101111111101",
    "X": "101101010101101", "Y": "101101010010010", "Z": "111001010100111",
}  # fmt: skip
_FONT = {
    c: np.array(list(bits), dtype=np.uint8).reshape(5, 3).astype(bool)
    for c, bits in _GLYPHS.items()
}

_BACKGROUND = (236, 236, 236)
_BELT = (214, 214, 214)
_STABLE = (190, 228, 190)
_STABLE_RIM = (60, 170, 80)
_UNSTABLE = (240, 192, 192)
_UNSTABLE_RIM = (210, 80, 80)
_BODY = (96, 116, 146)
_BODY_FALLEN = (186, 70, 70)
_OUTLINE = (40, 48, 66)
_LEG = (70, 70, 70)
_STANCE = (28, 140, 64)
_AIR = (250, 250, 250)
_AIR_RIM = (120, 120, 120)
_INK = (20, 20, 20)


class TopView:
    """Draws the robot seen from above, front up, left legs on the left.

    The layout (image size, body, mount points, where each zone puts a foot) is computed once, in
    body units scaled by ``scale`` pixels. A ground foot stands at its front or back position,
    filled; an airborne foot is drawn hollow where it is on its way forward through the air
    (between the ground zones around it in the cycle).
    """

    def __init__(self, model: HexapodModel, scale: int = 60) -> None:
        self.model = model
        self.scale = scale
        self.mounts = model.morphology.mounts
        half_length = (model.morphology.n_pairs - 1) / 2 + STROKE / 2 + 0.5
        self.band = 27  # the odometer text band at the top, in pixels
        self.height = self.band + round(2 * half_length * scale)
        self.width = round(4.0 * scale)
        self.origin = (self.band + half_length * scale, self.width / 2)  # (row, col) of x=y=0
        self.foot_x = _foot_positions(model.discretization)
        self.mount_rows, self.mount_cols = (
            self._rows(self.mounts[:, 0]),
            self._cols(self.mounts[:, 1]),
        )
        (self.top, self.bottom) = self._rows([self.mounts[0, 0] + 0.3, self.mounts[-1, 0] - 0.3])
        (self.left, self.right) = self._cols([0.55, -0.55])

    def _rows(self, x) -> np.ndarray:
        return self.origin[0] - np.asarray(x) * self.scale

    def _cols(self, y) -> np.ndarray:
        return self.origin[1] - np.asarray(y) * self.scale

    def draw(self, zones: np.ndarray, odometer: float, fallen: bool = False) -> np.ndarray:
        """Return the ``[H, W, 3]`` uint8 picture of the joint zones ``zones [n_legs]``."""
        img = np.empty((self.height, self.width, 3), dtype=np.uint8)
        img[:] = _BACKGROUND
        self._belt(img, odometer)
        ground = self.model.ground[zones]
        feet = np.stack([self._rows(self.mounts[:, 0] + self.foot_x[zones]), self.mount_cols], 1)
        stable = bool(self.model.support.holds(self.model.foot_code[zones] * ground))
        hull = _convex_hull(feet[ground])
        if len(hull) >= 3:
            _polygon(img, hull, _STABLE if stable else _UNSTABLE)
        _rectangle(img, self.top, self.bottom, self.left, self.right, _OUTLINE)
        body = _BODY_FALLEN if fallen else _BODY
        _rectangle(img, self.top + 2, self.bottom - 2, self.left + 2, self.right - 2, body)
        for a, b in zip(hull, hull[1:] + hull[:1], strict=True):  # the outline, over the body
            _segment(img, a, b, 2, _STABLE_RIM if stable else _UNSTABLE_RIM)
        r0, c0 = self.origin
        _segment(img, (r0, c0 - 6), (r0, c0 + 6), 2, _INK)  # the centre of mass
        _segment(img, (r0 - 6, c0), (r0 + 6, c0), 2, _INK)
        for j in range(self.model.n_legs):
            self._leg(img, j, feet[j], bool(ground[j]), self.model.discretization.names[zones[j]])
        _text(img, f"{odometer:.1f}", 4, 6, 3)
        if fallen:
            _text(img, "FALL", 4, self.width - 54, 3, _BODY_FALLEN)
        return img

    def _leg(self, img: np.ndarray, j: int, foot: np.ndarray, ground: bool, letter: str) -> None:
        mount = (self.mount_rows[j], self.mount_cols[j])
        left_leg = self.mounts[j, 1] > 0
        _segment(img, (mount[0], self.left if left_leg else self.right), mount, 3, _LEG)
        _segment(img, mount, foot, 3, _LEG)
        _disc(img, mount, 4, _INK)
        radius = 0.1 * self.scale
        _disc(img, foot, radius, _STANCE if ground else _AIR_RIM)
        if not ground:
            _disc(img, foot, radius - 3, _AIR)
        outward = -1 if left_leg else 1
        _text(img, letter, mount[0] - 10, mount[1] + outward * 0.42 * self.scale - 6, 4)

    def _belt(self, img: np.ndarray, odometer: float) -> None:
        """Stripes across the treadmill belt, moving backwards (down) as the robot walks."""
        period = 0.35 * self.scale  # not a divisor of a stroke: the belt visibly moves
        travel = odometer / self.model.config.clicks_per_stroke * STROKE * self.scale
        rows = np.arange(self.band, self.height)
        stripe = ((rows - self.band - travel) % period) < 3
        img[rows[stripe]] = _BELT


def _foot_positions(discretization: Discretization) -> np.ndarray:
    """``[n_zones]`` foot x offsets: ground zones front / back; airborne zones spread evenly on
    the way forward between the ground zones before and after them in the cycle."""
    n = discretization.n_zones
    x = np.where(
        discretization.foot_code == FOOT_FRONT,
        STROKE / 2,
        np.where(discretization.foot_code == FOOT_BACK, -STROKE / 2, 0.0),
    )
    ground = np.flatnonzero(discretization.ground)
    if ground.size == 0:
        return np.zeros(n)
    for start in ground:
        run = []
        k = (start + 1) % n
        while not discretization.ground[k]:
            run.append(k)
            k = (k + 1) % n
        for i, zone in enumerate(run):
            x[zone] = x[start] + (x[k] - x[start]) * (i + 1) / (len(run) + 1)
    return x


def _convex_hull(points: np.ndarray) -> list[tuple[float, float]]:
    """Monotone chain over a handful of points; the hull's vertices in order."""
    pts = sorted({(float(p[0]), float(p[1])) for p in points})
    if len(pts) < 3:
        return pts

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return half(pts) + half(pts[::-1])


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _window(img: np.ndarray, r0: float, r1: float, c0: float, c1: float):
    """The pixel grid of the image clipped to a bounding box: (rows [h, 1], cols [1, w], slices)."""
    h, w = img.shape[:2]
    rs = slice(max(0, int(np.floor(r0))), min(h, int(np.ceil(r1)) + 1))
    cs = slice(max(0, int(np.floor(c0))), min(w, int(np.ceil(c1)) + 1))
    rr = np.arange(rs.start, max(rs.start, rs.stop))[:, None] + 0.5
    cc = np.arange(cs.start, max(cs.start, cs.stop))[None, :] + 0.5
    return rr, cc, (rs, cs)


def _rectangle(img, top, bottom, left, right, color) -> None:
    rr, cc, box = _window(img, top, bottom, left, right)
    img[box][((rr >= top) & (rr <= bottom)) & ((cc >= left) & (cc <= right))] = color


def _disc(img, centre, radius, color) -> None:
    r, c = centre
    rr, cc, box = _window(img, r - radius, r + radius, c - radius, c + radius)
    img[box][(rr - r) ** 2 + (cc - c) ** 2 <= radius**2] = color


def _segment(img, a, b, thickness, color) -> None:
    (ra, ca), (rb, cb) = a, b
    pad = thickness / 2 + 1
    rr, cc, box = _window(
        img, min(ra, rb) - pad, max(ra, rb) + pad, min(ca, cb) - pad, max(ca, cb) + pad
    )
    dr, dc = rb - ra, cb - ca
    t = np.clip(((rr - ra) * dr + (cc - ca) * dc) / max(dr * dr + dc * dc, 1e-12), 0.0, 1.0)
    img[box][(rr - ra - t * dr) ** 2 + (cc - ca - t * dc) ** 2 <= (thickness / 2) ** 2] = color


def _polygon(img, vertices: list[tuple[float, float]], color) -> None:
    """Fill a convex polygon given by its vertices in order (either orientation)."""
    v = np.array(vertices)
    rr, cc, box = _window(img, v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max())
    a, b = v, np.roll(v, -1, axis=0)
    cross = (b[:, 0] - a[:, 0])[:, None, None] * (cc - a[:, 1, None, None]) - (b[:, 1] - a[:, 1])[
        :, None, None
    ] * (rr - a[:, 0, None, None])
    inside = np.all(cross >= 0, axis=0) | np.all(cross <= 0, axis=0)
    img[box][inside] = color


def _text(img, text: str, top: float, left: float, size: int, color=_INK) -> None:
    """Blit ``text`` in the 3 x 5 font, each font pixel ``size`` pixels square."""
    for i, char in enumerate(text.upper()):
        glyph = np.kron(_FONT.get(char, _FONT[" "]), np.ones((size, size), dtype=bool))
        r, c = round(top), round(left + i * 4 * size)
        h = min(glyph.shape[0], img.shape[0] - r)
        w = min(glyph.shape[1], img.shape[1] - c)
        if r >= 0 and c >= 0 and h > 0 and w > 0:
            img[r : r + h, c : c + w][glyph[:h, :w]] = color
