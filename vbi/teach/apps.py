"""Interactive figures for the notebooks (ipywidgets + Matplotlib).

A :class:`FigureApp`: controls and an ``Output`` widget set, on every change, to the new
figure (PNG) and a one-line summary, directly, so tests drive it without a notebook (set
``app.controls[name].value``, read ``app.summary``). ``import vbi`` does not load it.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Callable

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from vbi.model.cases import load_case
from vbi.model.galerkin import BeamConstants, galerkin_system
from vbi.model.options import Scenario, SolverOptions
from vbi.model.params import G
from vbi.solve.problems import MovingForceProblem, MovingMassProblem
from vbi.solve.solver import run, simulate


def figure_png(fig) -> str:
    """The figure as base64 PNG text (what a notebook stores)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    return base64.b64encode(buffer.getvalue()).decode("ascii")


class FigureApp:
    """Controls + an output area redrawn on every change.

    ``controls``: name -> ipywidgets value widget; ``draw(**values) -> (figure, summary
    text)``; ``debounce``: seconds a change waits for the next one before the model is re-run
    (in a running kernel only), so a dragged slider gives one recompute. Displayed, the app's
    MIME bundle also carries the initial figure as ``image/png`` (for pages rendered without
    a kernel) and the summary as ``text/plain``.
    """

    def __init__(self, controls: dict[str, widgets.ValueWidget],
                 draw: Callable[..., tuple[object, str]], debounce: float = 0.15):
        self.controls, self.draw, self.debounce = controls, draw, float(debounce)
        self.output = widgets.Output()
        self.status = widgets.Label(value="")  #: "computing…" while a figure is redrawn
        self.redraws, self.summary, self.png = 0, "", ""  # png: the current figure, base64
        self._pending = None  # the scheduled redraw of a burst of changes, if any
        for control in controls.values():
            control.observe(self._changed, names="value")
        # one row of controls that wraps in a narrow window, rather than clipping them
        row = widgets.HBox(list(controls.values()) + [self.status],
                           layout=widgets.Layout(flex_flow="row wrap"))
        self.ui = widgets.VBox([row, self.output])
        self.refresh()
        self.initial_png, self.initial_summary = self.png, self.summary

    def values(self) -> dict:
        return {name: control.value for name, control in self.controls.items()}

    def _changed(self, _change) -> None:
        """Coalesce: in a kernel, (re)start a short timer and redraw once when it fires;
        outside an event loop (tests, scripts) redraw at once."""
        import asyncio

        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            loop = None
        if loop is None or self.debounce <= 0:
            self.refresh()
            return
        if self._pending is not None:
            self._pending.cancel()
        self.status.value = "computing…"
        self._pending = loop.call_later(self.debounce, self._fire)

    def _fire(self) -> None:
        self._pending = None
        try:
            self.refresh()
        except Exception as exc:  # a callback's traceback would land in the log only
            self.status.value = f"error: {exc}"

    def refresh(self) -> None:
        """Re-run and replace the figure and the summary (status "computing…" meanwhile)."""
        self.status.value = "computing…"
        try:
            fig, text = self.draw(**self.values())
            png = figure_png(fig)
            plt.close(fig)
        finally:
            self.status.value = ""
        self.summary, self.png = text, png
        self.output.outputs = (
            {"output_type": "display_data", "metadata": {},
             "data": {"image/png": png, "text/plain": "<figure>"}},
            {"output_type": "stream", "name": "stdout", "text": text + "\n"},
        )
        self.redraws += 1

    def _repr_mimebundle_(self, include=None, exclude=None):
        return {**(self.ui._repr_mimebundle_() or {}), "image/png": self.initial_png,
                "text/plain": f"interactive figure (initial: {self.initial_summary})"}


def _slider(value, lo, hi, step, description, readout_format=".2f"):
    return widgets.FloatSlider(value=value, min=lo, max=hi, step=step, description=description,
                               readout_format=readout_format, continuous_update=False)


def _choice(description, options, value):
    return widgets.Dropdown(options=options, value=value, description=description)


# ----------------------------------------------------------------- notebook 02: Fig. 4
def moving_mass_app() -> FigureApp:
    """Example 1: deflection under the mass; C_d, speed, mass ratio, modes, convective."""
    case = load_case("moving-mass")
    controls = {
        "Cd": _slider(0.0, 0.0, 12.0, 0.5, "C_d (1/s)", ".1f"),
        "V": _slider(case.V, 1.0, 30.0, 0.5, "V (m/s)", ".1f"),
        "mass_ratio": _slider(case.mass_ratio, 0.01, 1.0, 0.01, "m/(ρA L)"),
        "n_modes": widgets.IntSlider(value=3, min=1, max=10, description="modes",
                                     continuous_update=False),
        "convective": widgets.Checkbox(value=True, description="convective terms"),
    }

    def draw(Cd, V, mass_ratio, n_modes, convective):
        c = case.replace(Cd=Cd, V=V, mass_ratio=mass_ratio)
        opts = SolverOptions(n_modes=n_modes)
        mass = simulate(c, options=opts, convective=convective, static=False)
        force = simulate(c, options=opts, inertia=False, static=False)
        fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
        rows = []
        for label, r, style in (("moving mass", mass, "-"),
                                ("moving force (no inertia)", force, "--")):
            wc, _ = r.contact_deflection()
            ax.plot(r.t, -wc, style, label=label)
            i = int(np.argmax(-wc))
            rows.append(f"{label}: peak {-wc[i]:.4f} m at t = {r.t[i]:.3f} s")
        ax.set(xlabel="t (s)", ylabel="deflection under the load, positive down (m)",
               title=f"C_d = {Cd:g} 1/s, V = {V:g} m/s, m/(ρA L) = {mass_ratio:g}, n = {n_modes}")
        ax.legend()
        return fig, "; ".join(rows)

    return FigureApp(controls, draw)


# ----------------------------------------------------------------- notebook 03: Fig. 6
def oscillator_limits(case, options: SolverOptions, scenario: Scenario | None = None):
    """The limits of a moving-oscillator case on its beam: its weight ``(m1 + m2) g`` as a
    constant force (a very soft spring) and ``m1 + m2`` rigidly attached (``k → ∞``).
    Returns ``{"moving force": Result, "moving mass": Result}``."""
    a = case.absolute()
    beam = galerkin_system("linear", options.n_modes,
                           BeamConstants(L=case.L, rhoA=case.rhoA, EI=case.EI, zeta=case.zeta))
    common = {"V": a["V"], "t0": 0.0, "t_end": case.L / a["V"],
              "dt": options.dt or case.default_dt()}
    total = a["m1"] + a["m2"]
    problems = {"moving force": MovingForceProblem(beam, **common, F=total * G),
                "moving mass": MovingMassProblem(beam, **common, mass=total)}
    scenario = Scenario(model="linear") if scenario is None else scenario
    return {name: run(p, case, scenario, options, static=False)
            for name, p in problems.items()}


def response_factors(result, case) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(tV/L, D_d at the contact, D_d at midspan)``, D_d = −w / D_st (positive down)."""
    tau = result.t * result.problem.V / case.L
    wc, on = result.contact_deflection()
    return tau, np.where(on, -wc / case.D_st, np.nan), -result.midspan / case.D_st


def oscillator_app() -> FigureApp:
    """Example 2: D_d at the contact point and at midspan; μ, α, κ, ζ_v, m1/m2."""
    case = load_case("moving-oscillator")
    controls = {
        "mu": _slider(case.mu, 0.02, 1.0, 0.02, "μ"),
        "alpha": _slider(case.alpha, 0.05, 1.5, 0.05, "α"),
        "kappa": _slider(case.kappa, 0.1, 5.0, 0.1, "κ"),
        "zeta_v": _slider(case.zeta_v, 0.0, 1.0, 0.025, "ζ_v", ".3f"),
        "unsprung_ratio": _slider(case.unsprung_ratio, 0.0, 2.0, 0.05, "m1/m2"),
        "ics": _choice("initial", ["zero", "static"], "zero"),
    }

    def draw(mu, alpha, kappa, zeta_v, unsprung_ratio, ics):
        c = case.replace(mu=mu, alpha=alpha, kappa=kappa, zeta_v=zeta_v,
                         unsprung_ratio=unsprung_ratio)
        r = simulate(c, ics=ics, static=False)
        tau, dd_c, dd_m = response_factors(r, c)
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), sharex=True, layout="constrained")
        axes[0].plot(tau, dd_c)
        axes[1].plot(tau, dd_m)
        for ax, title in zip(axes, ("(a) at the contact point", "(b) at midspan"), strict=True):
            ax.set(xlabel="tV/L", ylabel="response factor D_d", title=title)
        text = (f"peak D_d: contact {np.nanmax(dd_c):.3f}, midspan {np.max(dd_m):.3f} "
                f"(μ={mu:g}, α={alpha:g}, κ={kappa:g}, ζ_v={zeta_v:g}, m1/m2={unsprung_ratio:g}, "
                f"{ics} ICs)")
        return fig, text

    return FigureApp(controls, draw)


# ------------------------------------------------------- notebooks 04-08: Figs. 7-12
def _study_controls(road="B", model="local"):
    return {"model": _choice("nonlinear", ["local", "integrated"], model),
            "ics": _choice("initial", ["zero", "static"], "zero"),
            "road": _choice("road", ["none", "A", "B", "C", "D", "E"], road),
            "seed": widgets.IntText(value=0, description="seed")}


def time_history_app(quantity: str = "beam", extra=()) -> FigureApp:
    """Figs. 7 (``quantity="beam"``: midspan w, w_t, w_tt) and 8 (``"body"``: u1 and its
    rates), linear against the chosen nonlinear model; speed as a control, and the
    ``extra`` controls of :func:`_extra_controls` (e.g. ``("P_ratio",)``)."""
    case = load_case("table2")
    controls = _study_controls()
    controls.update(_extra_controls(case, ["V", *[e for e in extra if e != "V"]]))

    def draw(model, ics, road, seed, **more):
        c, damping = _apply_extra(case, more)
        runs = {m: simulate(c, model=m, ics=ics, road=road, seed=seed, static=False,
                            **damping) for m in ("linear", model)}
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.3), layout="constrained")
        text, L = [], c.beam.L
        labels = (("w(L/2) (m)", "w_t(L/2) (m/s)", "w_tt(L/2) (m/s²)") if quantity == "beam"
                  else ("u1 (m)", "du1/dt (m/s)", "d²u1/dt² (m/s²)"))
        for name, r in runs.items():
            series = ((r.midspan, r.w_t(L / 2), r.w_tt(L / 2)) if quantity == "beam"
                      else (r.vehicle("u1"), r.vehicle("u1", 1), r.vehicle("u1", 2)))
            for ax, y, label in zip(axes, series, labels, strict=True):
                ax.plot(r.t, y, label=name)
                ax.set(xlabel="t (s)", ylabel=label)
            text.append(f"{name}: min {series[0].min():.5f} m")
        axes[0].legend()
        return fig, "; ".join(text)

    return FigureApp(controls, draw)


#: damping choices of the impact app: label -> scenario settings
DAMPING_CHOICES = {
    "Kelvin-Voigt (η)": {},
    "modal ζ = 0.02": {"damping": "modal", "damping_ratio": 0.02},
    "modal ζ = 0.05": {"damping": "modal", "damping_ratio": 0.05},
    "Rayleigh ζ = 0.02": {"damping": "rayleigh", "damping_ratio": 0.02},
}


def _extra_controls(case, extra) -> dict:
    """Optional controls of the study apps: ``"eta"`` (Kelvin-Voigt η), ``"V"`` (speed),
    ``"P_ratio"`` (prestress), ``"damping"`` (the damping model)."""
    known = {
        "eta": lambda: _slider(case.beam.eta, 0.0, 0.1, 0.005, "η (s)", ".3f"),
        "V": lambda: _slider(case.V, 5.0, 85.0, 1.0, "V (m/s)", ".0f"),
        "P_ratio": lambda: _slider(case.beam.P_ratio, 0.0, 0.6, 0.05, "P/P_cr", ".2f"),
        "damping": lambda: _choice("damping", list(DAMPING_CHOICES), "Kelvin-Voigt (η)"),
    }
    unknown = [name for name in extra if name not in known]
    if unknown:
        raise ValueError(f"unknown extra control {unknown[0]!r}; known: {', '.join(known)}")
    return {name: known[name]() for name in extra}


def _apply_extra(case, values: dict) -> tuple[object, dict]:
    """The case and the scenario settings of the extra controls' ``values``."""
    changes = {k: values[k] for k in ("eta", "V", "P_ratio") if k in values}
    options = dict(DAMPING_CHOICES[values["damping"]]) if "damping" in values else {}
    return (case.replace(**changes) if changes else case), options


def impact_app(param: str, values, xlabel: str, case=None, extra=()) -> FigureApp:
    """Figs. 10-12: impact factor against ``param``, linear and nonlinear; ``extra``
    adds controls for the study's own parameters (see :func:`_extra_controls`)."""
    from vbi.studies.paper import impact_sweep

    case = case or load_case("table2")
    controls = _study_controls()
    controls.update(_extra_controls(case, [e for e in extra if e != param]))

    def draw(model, ics, road, seed, **more):
        run_case, damping = _apply_extra(case, more)
        ip = impact_sweep(param, values, models=("linear", model), case=run_case, ics=ics,
                          road=road, seed=seed, progress=False, **damping)
        fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
        for name, y in ip.items():
            ax.plot(values, y, "o-", label=name)
        ax.set(xlabel=xlabel, ylabel="impact factor IP")
        ax.legend()
        i = int(np.argmax(ip[model]))
        return fig, (f"{model}: IP max {ip[model][i]:.3f} at {param} = {values[i]:g}; "
                     f"linear max {np.max(ip['linear']):.3f}")

    return FigureApp(controls, draw)


def roughness_app() -> FigureApp:
    """Fig. 9: body and midspan accelerations for a road class, seed and speed; optional
    unilateral tyres (a wheel may leave the road)."""
    case = load_case("table2")
    controls = _study_controls(road="C")
    controls["V"] = _slider(case.V, 5.0, 85.0, 1.0, "V (m/s)", ".0f")
    controls["unilateral"] = widgets.Checkbox(value=False, description="unilateral tyres")

    def draw(model, ics, road, seed, V, unilateral):
        c = case.replace(V=V)
        r = simulate(c, model=model, ics=ics, road=road, seed=seed, unilateral=unilateral,
                     static=False)
        fig, axes = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True, layout="constrained")
        axes[0].plot(r.t, r.vehicle("u1", 2), lw=0.8)
        axes[1].plot(r.t, r.w_tt(c.beam.L / 2), lw=0.8)
        axes[0].set_ylabel("body acc. (m/s²)")
        axes[1].set(ylabel="midspan acc. (m/s²)", xlabel="t (s)")
        s = r.summary()
        rms = float(np.sqrt(np.mean(r.vehicle("u1", 2)[r.t > 0.2] ** 2)))
        lost = (f"contact lost during the crossing at t = {s['t_contact_lost']:.3f} s"
                if s["contact_lost"] else "no loss of contact during the crossing")
        if s["tension_at_start"]:  # zero ICs: an unstretched tyre put on a rough road
            lost += " (a tyre starts in tension: an artefact of the zero initial conditions)"
        return fig, (f"class {road}, seed {seed}, V = {V:g} m/s: body RMS {rms:.3f} m/s², "
                     f"midspan peak {s['a_mid_peak']:.3f} m/s², {lost}")

    return FigureApp(controls, draw)


# ------------------------------------------------------------ notebook 11: Monte Carlo
def monte_carlo_app(speeds, table) -> FigureApp:
    """Notebook 11: the impact factor over many roads, from a table already computed
    (:func:`vbi.studies.paper.monte_carlo`), by road class, ICs, model and allowance."""
    from vbi.studies.paper import AASHTO_IM, exceedance

    speeds = np.asarray(speeds, dtype=float)
    classes = sorted({road for road, _ in table})
    ics_choices = [i for i in ("zero", "static") if any(k[1] == i for k in table)]
    models = list(next(iter(table.values())))
    controls = {
        "road": _choice("road", classes, classes[0]),
        "ics": _choice("initial", ics_choices, ics_choices[0]),
        "model": _choice("model", models, models[-1]),
        "allowance": _slider(AASHTO_IM, 0.05, 1.0, 0.01, "IM"),  # (a longer label is cut)
    }

    def draw(road, ics, model, allowance):
        if (road, ics) not in table:
            fig, ax = plt.subplots(figsize=(6, 2), layout="constrained")
            ax.set_axis_off()
            ax.text(0.5, 0.5, f"class {road} with {ics} ICs was not computed", ha="center")
            return fig, f"class {road}, {ics} ICs: not in the table"
        ip = table[(road, ics)][model]
        lo, mid, hi = np.quantile(ip, [0.05, 0.5, 0.95], axis=1)
        p = exceedance(ip, allowance)
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), layout="constrained")
        axes[0].fill_between(speeds, lo, hi, alpha=0.3, label="5-95 % of the roads")
        axes[0].plot(speeds, mid, label="median")
        axes[0].plot(speeds, ip.mean(axis=1), "--", label="mean")
        axes[0].plot(speeds, ip[:, 0], "k.", ms=4, label="one road (seed 0)")
        axes[0].axhline(allowance, color="C3", lw=1, label=f"allowance IM = {allowance:.2f}")
        axes[0].set(xlabel="speed V (m/s)", ylabel="impact factor IP")
        axes[0].legend(fontsize=7)
        axes[1].plot(speeds, p, "o-", color="C3")
        axes[1].set(ylim=(-0.03, 1.03), xlabel="speed V (m/s)", ylabel=f"P(IP > {allowance:.2f})")
        fig.suptitle(f"class {road}, {ics} initial conditions, {model}, "
                     f"{ip.shape[1]} roads", fontsize=10)
        i = int(np.argmax(p))
        return fig, (f"class {road}, {ics} ICs, {model}: P(IP > {allowance:.2f}) largest "
                     f"{p[i]:.2f} at {speeds[i]:g} m/s; mean IP largest "
                     f"{ip.mean(axis=1).max():.3f}; 95 % quantile largest {hi.max():.3f}")

    return FigureApp(controls, draw)


# ------------------------------------------------------------ notebook 12: vehicles
#: (names, directions, lanes) of the app's choices: one vehicle, a pair one after the other
#: (+), or a pair meeting (⇄: the second enters at x = L on its own lane, an independent road)
VEHICLE_CHOICES = {
    **{name: ([name], [1], [0])
       for name in ("sprung-mass", "quarter-car", "half-car", "tractor-semitrailer")},
    "half-car + half-car": (["half-car", "half-car"], [1, 1], [0, 0]),
    "quarter-car + half-car": (["quarter-car", "half-car"], [1, 1], [0, 0]),
    "half-car ⇄ half-car": (["half-car", "half-car"], [1, -1], [0, 1]),
    "tractor-semitrailer ⇄ half-car": (["tractor-semitrailer", "half-car"], [1, -1], [0, 1]),
}


def vehicle_app() -> FigureApp:
    """Library vehicles on the Table 2 beam (static ICs, local model): the vehicle (or a
    pair, one behind the other or meeting), the gap, the speed, an acceleration (negative:
    braking) and the road class; the midspan deflection with the static one, and the IP."""
    from vbi.studies.paper import vehicles_until_clear

    case = load_case("table2")
    controls = {
        "vehicles": _choice("vehicles", list(VEHICLE_CHOICES), "half-car + half-car"),
        "spacing": _slider(10.0, 0.0, 40.0, 1.0, "gap (m)", ".0f"),
        "V": _slider(15.0, 5.0, 40.0, 1.0, "V (m/s)", ".0f"),
        "accel": _slider(0.0, -8.0, 3.0, 0.5, "a (m/s²)", ".1f"),
        "road": _choice("road", ["none", "A", "B", "C", "D", "E"], "B"),
    }

    def draw(vehicles, spacing, V, accel, road):
        names, directions, lanes = VEHICLE_CHOICES[vehicles]
        c = case.replace(V=V)
        gap = spacing if len(names) > 1 else 0.0  # one vehicle: the gap slider says nothing
        t_end = vehicles_until_clear(c, names, gap, directions)
        if accel < 0:  # a braking vehicle: long enough to stop and settle a little
            t_end = max(t_end, V / -accel + 2.0)
        r = simulate(c, vehicles=names, spacing=gap, accel=accel, t_end=t_end, road=road,
                     directions=directions, seed_offsets=lanes, model="local", ics="static")
        fig, ax = plt.subplots(figsize=(8, 3.4), layout="constrained")
        ax.plot(r.t, 1000 * r.midspan, lw=1, label="dynamic")
        ax.plot(r.t, 1000 * r.static["w_mid"], "k--", lw=1, label="static (same positions)")
        ax.set(xlabel="t (s)", ylabel="midspan deflection w (mm)")
        ax.legend(fontsize=8)
        s = r.summary()
        if s["impact_factor"] is not None:
            end = f"IP = {s['impact_factor']:.3f}"
        else:
            p = r.problem
            front = float(p.travel_positions(r.t[-1:])[0][p.owner == 0].max())
            end = f"vehicle 1 stops {front:.1f} m past its end of the beam: no impact factor"
        way = (f", gap {spacing:g} m" if "+" in vehicles else
               ", meeting, each on its own lane" if "⇄" in vehicles else "")
        every = " (every vehicle)" if accel and len(names) > 1 else ""
        text = (f"{vehicles}{way}, road {road}, V = {V:g} m/s, a = {accel:g} m/s²{every}: "
                f"peak midspan {1000 * s['w_mid_peak']:.1f} mm at t = "
                f"{s['t_w_mid_peak']:.2f} s, {end}")
        ax.set_title(text, fontsize=8)
        return fig, text

    return FigureApp(controls, draw)
