"""The picture of the system: the beam and the half-car with every symbol and sign.

:func:`draw_system` draws the simply supported beam (pinned, axial compression ``P``), the
road ``r(x)`` and the half-car of docs/MODEL.md section 3 with every mass, spring, damper,
distance and contact point: ``w, u1, u2, u3`` positive **up**, pitch ``θ`` **nose-up**
(counter-clockwise), ``x`` and ``V`` to the right. It returns what it drew (labels and
arrow directions), so the picture is tested like code. :func:`draw_vehicle` draws a
library vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Schematic:
    """What :func:`draw_system` drew."""

    fig: object
    ax: object
    labels: set[str] = field(default_factory=set)
    #: name -> (x, y, dx, dy) of each sign-convention arrow
    arrows: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    #: +1 for a counter-clockwise rotation arrow (pitch)
    rotation: dict[str, int] = field(default_factory=dict)
    fontsize: float = 11  #: of the labels, unless told

    def label(self, x, y, text, **kw):
        """Write ``text`` centred at ``(x, y)`` and record it."""
        self.ax.text(x, y, text, **{"ha": "center", "va": "center", "fontsize": self.fontsize,
                                    **kw})
        self.labels.add(text)

    def arrow(self, name, x, y, dx, dy, text=None, color="C3", **kw):
        """A recorded sign-convention arrow from ``(x, y)`` by ``(dx, dy)``, ``text`` at its tip."""
        from matplotlib.patches import FancyArrowPatch

        self.ax.add_patch(FancyArrowPatch((x, y), (x + dx, y + dy), arrowstyle="-|>",
                                          mutation_scale=14, color=color, lw=1.5))
        self.arrows[name] = (x, y, dx, dy)
        if text:
            self.label(x + dx + (0.25 if dx else 0.0), y + dy + (0.2 if dy else 0.0), text,
                       color=color, **kw)


def _canvas(ax, figsize, fontsize=11) -> Schematic:
    """A :class:`Schematic` on ``ax``, or on a new figure of ``figsize``."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
    return Schematic(ax.figure, ax, fontsize=fontsize)


def _strut(ax, x, y0, y1, gap=0.2, widths=(0.12, 0.14), damped=True):
    """From ``y0`` up to ``y1``: a spring (5 turns) ``gap`` left of ``x`` and, if ``damped``,
    a damper ``gap`` right of it; ``widths`` of the spring's zigzag and the damper's pot."""
    xs, ys = np.full(13, x - gap), np.linspace(y0, y1, 13)
    xs[2:-2] += widths[0] * (-1.0) ** np.arange(1, 10)
    ax.plot(xs, ys, color="k", lw=1)
    if damped:
        xd, w, mid = x + gap, widths[1], 0.5 * (y0 + y1)
        ax.plot([xd, xd], [y0, mid - 0.05], color="k", lw=1)
        ax.plot([xd - w, xd - w, xd + w, xd + w],
                [mid + 0.12, mid - 0.08, mid - 0.08, mid + 0.12], color="k", lw=1)
        ax.plot([xd - 0.7 * w, xd + 0.7 * w], [mid + 0.02, mid + 0.02], color="k", lw=2)
        ax.plot([xd, xd], [mid + 0.02, y1], color="k", lw=1)


def draw_system(ax=None) -> Schematic:
    """Draw the beam and the half-car with their symbols and sign conventions."""
    out = _canvas(ax, (11, 5.2))
    h = 0.35  # the beam's depth in drawing units (the beam from 0 to L = 10)
    _draw_beam(out, 10.0, h)
    _draw_half_car(out, h)
    out.ax.set(xlim=(-3.2, 13.4), ylim=(-1.8, h + 4.6), aspect="equal")
    out.ax.axis("off")
    return out


def _draw_beam(out: Schematic, L: float, h: float) -> None:
    """The road (a little rough), the beam on its pins, the axial compression, the axes."""
    from matplotlib.patches import Polygon, Rectangle

    ax, arrow, label = out.ax, out.arrow, out.label
    xr = np.linspace(-3.0, 13.0, 400)
    rough = 0.04 * np.sin(2.3 * xr) + 0.025 * np.sin(5.1 * xr + 1.0)
    ax.plot(xr[xr < 0], rough[xr < 0], color="0.4", lw=1.2)
    ax.plot(xr[xr > L], rough[xr > L], color="0.4", lw=1.2)
    ax.plot(xr[(xr >= 0) & (xr <= L)], h + rough[(xr >= 0) & (xr <= L)], color="0.4",
            lw=1.0, ls=":")
    label(-2.2, 0.35, "road r(x)", color="0.3", fontsize=10)
    ax.add_patch(Rectangle((0.0, 0.0), L, h, facecolor="0.85", edgecolor="k"))
    label(L / 2, -0.95, "beam: EI, EA, ρA, η, L   (w positive up)", fontsize=10)
    for xs in (0.0, L):
        ax.add_patch(Polygon([[xs, 0.0], [xs - 0.3, -0.5], [xs + 0.3, -0.5]],
                             facecolor="white", edgecolor="k"))
        ax.plot([xs - 0.45, xs + 0.45], [-0.55, -0.55], color="k", lw=1.5)
        label(xs, -0.8, "pin", fontsize=9)
    # axial compression P at both ends, pointing inward
    arrow("P_left", -1.3, h / 2, 1.1, 0.0, color="C2")
    arrow("P_right", L + 1.3, h / 2, -1.1, 0.0, color="C2")
    label(-1.45, h / 2 + 0.35, "P", color="C2")
    label(L + 1.45, h / 2 + 0.35, "P", color="C2")
    # axes: x to the right from the left support, w up
    arrow("x", 0.0, -1.45, 1.6, 0.0, "x", color="k")
    arrow("w", 8.9, h, 0.0, 0.8, "w(x,t)")


def _draw_half_car(out: Schematic, h: float) -> None:
    """The paper's half-car on the beam, every spring, damper, mass, DOF and distance named."""
    from matplotlib.patches import Circle, FancyArrowPatch, Rectangle

    ax, arrow, label = out.ax, out.arrow, out.label
    x1, e1, e2 = 3.0, 1.8, 2.0
    x2, xc = x1 + e1 + e2, x1 + e1
    tyre_top, axle_y, susp_top, body_y = h + 0.9, h + 1.15, h + 2.3, h + 2.3
    for xa, m, k_t, c_t, k_s, c_s, u in ((x1, "m2", "k2", "c2", "k1", "c1", "u2"),
                                        (x2, "m3", "k4", "c4", "k3", "c3", "u3")):
        _strut(ax, xa, h, tyre_top)
        ax.add_patch(Circle((xa, axle_y), 0.28, facecolor="0.7", edgecolor="k"))
        label(xa, axle_y, m, fontsize=9)
        label(xa - 0.55, h + 0.45, k_t, fontsize=9)
        label(xa + 0.6, h + 0.45, c_t, fontsize=9)
        _strut(ax, xa, axle_y + 0.28, susp_top)
        label(xa - 0.55, axle_y + 0.72, k_s, fontsize=9)
        label(xa + 0.6, axle_y + 0.72, c_s, fontsize=9)
        arrow(u, xa - 0.95, axle_y - 0.2, 0.0, 0.55, u)
    ax.add_patch(Rectangle((x1 - 0.6, body_y), x2 - x1 + 1.2, 0.9, facecolor="0.95",
                           edgecolor="k"))
    ax.plot([xc], [body_y + 0.45], "ko", ms=5)
    label(xc + 0.75, body_y + 0.5, "m1, I1", fontsize=10)
    arrow("u1", x1 - 1.2, body_y + 0.1, 0.0, 0.7, "u1")
    # pitch, nose-up = counter-clockwise for a vehicle moving to the right
    ax.add_patch(FancyArrowPatch((x2 + 0.9, body_y + 0.95), (x2 + 0.1, body_y + 1.55), lw=1.3,
                                 connectionstyle="arc3,rad=0.5", arrowstyle="-|>",
                                 mutation_scale=12, color="C3"))
    out.rotation["theta"] = +1
    label(x2 + 1.75, body_y + 1.35, "θ (nose up)", color="C3", fontsize=10)
    # distances e1 (rear axle behind the centre of mass), e2 (front axle ahead)
    yd = body_y + 1.15
    for a, b, name in ((x1, xc, "e1"), (xc, x2, "e2")):
        ax.annotate("", (a, yd), (b, yd), arrowprops={"arrowstyle": "<->", "lw": 0.8})
        label(0.5 * (a + b), yd + 0.2, name, fontsize=10)
    # contact points and the speed
    for xa, name in ((x1, "x1 = Vt − ℓ"), (x2, "x2 = Vt")):
        ax.plot([xa, xa], [h - 0.05, -0.25], color="C0", lw=0.8, ls="--")
        label(xa, -0.4, name, color="C0", fontsize=9)
    arrow("V", x2 + 0.9, body_y + 0.45, 1.2, 0.0, "V", color="C0")
    label(xc, h + 4.35, "rear (1)            half-car            front (2)", fontsize=9,
          color="0.3")


def draw_vehicle(vehicle, ax=None) -> Schematic:
    """Draw a library vehicle (:class:`vbi.vehicles.Vehicle`) from its description: bodies
    as boxes (centre of mass a dot), groups as wheels (a walking beam a bar) on springs and
    dampers, tyres as springs (and dampers where damped), hitches as triangles; lengths to
    scale (m), heights schematic. Returns what it drew (one label per part)."""
    from matplotlib.patches import Circle, Polygon

    out = _canvas(ax, (8, 2.6), fontsize=8)
    ax, label = out.ax, out.label
    bodies, groups = vehicle.body_positions(), vehicle.group_positions()
    front = float(vehicle.tyre_positions().max())

    def at(xi):  # drawing x: metres from the front tyre (the rest is to the left)
        return xi - front

    road, tyre_top, axle_y, body_y = 0.0, 0.55, 0.75, 1.7
    span = max(1.0, -min(at(x) for x in vehicle.tyre_positions()))
    ax.plot([-span - 1.5, 1.5], [road, road], color="0.4", lw=1.2)
    # a trailing body is drawn higher, over the hitch of the body it rests on
    level = {b.name: body_y + (0.45 if any(h.rear == b.name for h in vehicle.hitches)
                               else 0.0) for b in vehicle.bodies}
    rows = _label_rows(vehicle, {g: at(x) for g, x in groups.items()}, span)
    for g in vehicle.groups:
        xg = at(groups[g.name])
        for t in g.tyres:
            xt = xg + t.position
            _strut(ax, xt, road, tyre_top, 0.12, (0.07, 0.08), damped=t.damping > 0)
            ax.add_patch(Circle((xt, axle_y), 0.2, facecolor="0.7", edgecolor="k"))
        if len(g.tyres) > 1:  # the walking beam
            ends = [xg + t.position for t in g.tyres]
            ax.plot([min(ends), max(ends)], [axle_y, axle_y], color="k", lw=3)
        label(xg, road - 0.25 - 0.4 * rows[g.name], g.name)
        if g.body is not None:
            _strut(ax, xg, axle_y + 0.2, level[g.body], 0.12, (0.07, 0.08), g.damping > 0)
    _draw_bodies(out, vehicle, at, level)
    for h in vehicle.hitches:
        xh = at(bodies[h.front]) + h.front_position
        ax.add_patch(Polygon([[xh, body_y + 0.5], [xh - 0.2, body_y + 0.95],
                              [xh + 0.2, body_y + 0.95]], facecolor="C1", edgecolor="k"))
        label(xh + 0.55, body_y + 0.3, "hitch", color="C1")
    ax.annotate("", (1.3, body_y + 0.25), (0.5, body_y + 0.25),
                arrowprops={"arrowstyle": "-|>", "color": "C0"})
    label(1.0, body_y + 0.5, "V", color="C0")
    ax.set(xlim=(-span - 1.6, 1.8), ylim=(-0.7 if any(rows.values()) else -0.3, body_y + 1.6),
           aspect="equal")
    ax.axis("off")
    dofs, k = len(vehicle.equations().dofs), sum(len(g.tyres) for g in vehicle.groups)
    ax.set_title(f"{vehicle.name}: {dofs} DOF{'s' if dofs > 1 else ''}, "
                 f"{k} tyre{'s' if k > 1 else ''}", fontsize=9)
    return out


def _label_rows(vehicle, x_of: dict, span: float) -> dict:
    """The row (0, or 1 below) of each group's name: a name that would overlap its
    neighbour's, from the front, goes one row lower."""
    per_char = 0.062 * (span + 3.4) / 8.0  # m of drawing per character at fontsize 8
    rows, previous = {}, None
    for g in sorted(vehicle.groups, key=lambda g: x_of[g.name]):
        x, half = x_of[g.name], 0.5 * len(g.name) * per_char
        rows[g.name] = int(previous is not None and rows[previous[0]] == 0
                           and x - half < previous[1] + previous[2] + 0.3)
        previous = (g.name, x, half)
    return rows


def _draw_bodies(out: Schematic, vehicle, at, level: dict) -> None:
    """Each body a box spanning its supports and hitch points, its centre of mass a dot."""
    from matplotlib.patches import Rectangle

    bodies, groups = vehicle.body_positions(), vehicle.group_positions()
    for b in vehicle.bodies:
        xb = at(bodies[b.name])
        points = [at(groups[g.name]) for g in vehicle.groups if g.body == b.name]
        points += [xb + h.front_position for h in vehicle.hitches if h.front == b.name]
        points += [xb + h.rear_position for h in vehicle.hitches if h.rear == b.name]
        lo, hi = min(points + [xb]) - 0.4, max(points + [xb]) + 0.4
        y = level[b.name]
        out.ax.add_patch(Rectangle((lo, y), hi - lo, 0.5, facecolor="0.95", edgecolor="k"))
        out.ax.plot([xb], [y + 0.25], "ko", ms=4)
        out.label(xb, y + 0.75, b.name)
