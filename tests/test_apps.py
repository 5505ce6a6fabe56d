"""The notebooks' widgets: changing a control re-runs the model and replaces the figure."""

import numpy as np
import pytest

pytest.importorskip("ipywidgets")

from vbi import load_case  # noqa: E402
from vbi.solve.solver import simulate  # noqa: E402
from vbi.teach import apps  # noqa: E402


def _png(app):
    return app.output.outputs[0]["data"]["image/png"]


def test_moving_mass_app_redraws_on_every_control():
    app = apps.moving_mass_app()
    assert app.redraws == 1 and len(_png(app)) > 1000
    before, summary = _png(app), app.summary
    app.controls["Cd"].value = 9.0
    assert app.redraws == 2 and _png(app) != before and app.summary != summary
    # the summary is the model's answer for the new value
    wc, _ = simulate(load_case("moving-mass", Cd=9.0), static=False).contact_deflection()
    assert f"peak {-wc.min():.4f} m" in app.summary
    for name, value in (("V", 12.0), ("mass_ratio", 0.5), ("n_modes", 5),
                        ("convective", False)):
        count = app.redraws
        app.controls[name].value = value
        assert app.redraws == count + 1, name
    assert app.output.outputs[1]["text"].startswith("moving mass: peak")


def test_oscillator_app_redraws_on_every_control():
    app = apps.oscillator_app()
    first = app.summary
    for name, value in (("mu", 0.5), ("alpha", 0.3), ("kappa", 2.0), ("zeta_v", 0.3),
                        ("unsprung_ratio", 0.0)):
        count = app.redraws
        app.controls[name].value = value
        assert app.redraws == count + 1, name
    assert app.summary != first and "κ=2" in app.summary


def test_oscillator_limits_bracket_the_oscillator():
    """The rigid limit (moving mass) and the moving force are the two ends: a very stiff
    suspension approaches the moving mass, and the moving force has no inertia."""
    case = load_case("moving-oscillator")
    from vbi.model.options import SolverOptions

    limits = apps.oscillator_limits(case, SolverOptions())
    stiff = simulate(case.replace(kappa=40.0, zeta_v=0.0), ics="static", static=False)
    _, _, dd_mass = apps.response_factors(limits["moving mass"], case)
    _, _, dd_stiff = apps.response_factors(stiff, case)
    assert np.max(np.abs(dd_stiff - dd_mass)) < 0.05 * np.max(np.abs(dd_mass))


@pytest.mark.parametrize("quantity", ["beam", "body"])
def test_time_history_app_redraws(quantity):
    app = apps.time_history_app(quantity)
    first = app.summary
    for name, value in (("model", "integrated"), ("ics", "static"), ("road", "none"),
                        ("seed", 3), ("V", 30.0)):
        count = app.redraws
        app.controls[name].value = value
        assert app.redraws == count + 1, name
    assert app.summary != first


def test_impact_app_redraws():
    app = apps.impact_app("V", [10.0, 40.0], "V (m/s)")
    first = app.summary
    app.controls["ics"].value = "static"
    assert app.redraws == 2 and app.summary != first


def test_roughness_app_redraws():
    app = apps.roughness_app()
    first = app.summary
    for name, value in (("road", "D"), ("unilateral", True), ("seed", 2), ("V", 30.0)):
        count = app.redraws
        app.controls[name].value = value
        assert app.redraws == count + 1, name
    assert app.summary != first and "class D" in app.summary


def test_impact_app_controls_the_studys_own_parameters():
    """η, the speed and the damping model are controls of the span study (notebook 06); the
    summary after a change is what impact_sweep gives for the new values."""
    from vbi.studies.paper import impact_sweep

    spans = [12.0, 18.0]
    app = apps.impact_app("L", spans, "span L (m)", extra=("eta", "V", "damping"))
    for name, value in (("eta", 0.05), ("V", 25.0), ("damping", "modal ζ = 0.05")):
        count = app.redraws
        app.controls[name].value = value
        assert app.redraws == count + 1, name
    ip = impact_sweep("L", spans, models=("local",), case=load_case("table2", eta=0.05, V=25.0),
                      damping="modal", damping_ratio=0.05, progress=False)["local"]
    assert f"IP max {ip.max():.3f}" in app.summary
    with pytest.raises(ValueError, match="unknown extra control"):
        apps.impact_app("L", spans, "L", extra=("span",))


def test_oscillator_app_has_the_initial_conditions():
    app = apps.oscillator_app()
    app.controls["ics"].value = "static"
    case = load_case("moving-oscillator")
    r = simulate(case, ics="static", static=False)
    _, _, dd_m = apps.response_factors(r, case)
    assert f"midspan {np.max(dd_m):.3f}" in app.summary and "static ICs" in app.summary


def test_time_history_app_prestress_control():
    app = apps.time_history_app("beam", extra=("P_ratio",))
    first = app.summary
    app.controls["P_ratio"].value = 0.4
    assert app.summary != first


def test_apps_wrap_their_controls_say_when_they_compute_and_fit_1024_px():
    """Narrow windows wrap the controls instead of clipping them; the status label reads
    'computing…' while a figure is redrawn and is empty afterwards; the widest figure (Figs.
    7-8, three panels) fits a 1024 px window at the apps' 90 dpi."""
    import base64
    import struct

    seen, holder = [], {}

    def draw(a):
        if "app" in holder:
            seen.append(holder["app"].status.value)
        fig, ax = apps.plt.subplots()
        ax.plot([0, a])
        return fig, f"a = {a}"

    app = holder["app"] = apps.FigureApp({"a": apps._slider(1.0, 0.0, 2.0, 0.5, "a")}, draw)
    app.controls["a"].value = 2.0
    assert seen == ["computing…"] and app.status.value == ""
    row = app.ui.children[0]
    assert row.layout.flex_flow == "row wrap" and app.status in row.children
    wide = apps.time_history_app("beam")
    png = base64.b64decode(wide.output.outputs[0]["data"]["image/png"])
    width = struct.unpack(">I", png[16:20])[0]  # PNG header: IHDR width
    assert width <= 1024, width


def _toy_app(debounce=0.15):
    calls = []

    def draw(a):
        calls.append(a)
        fig, ax = apps.plt.subplots()
        ax.plot([0, a])
        return fig, f"a = {a}"

    app = apps.FigureApp({"a": apps._slider(1.0, 0.0, 5.0, 0.5, "a")}, draw, debounce=debounce)
    return app, calls


def test_a_burst_of_changes_in_a_kernel_gives_one_redraw_with_the_last_value():
    """Inside a running event loop (a kernel, Voilà) five quick arrow presses coalesce into
    one recompute, of the last value; the status says 'computing…' until it is done."""
    import asyncio

    app, calls = _toy_app()

    async def presses():
        for value in (1.5, 2.0, 2.5, 3.0, 3.5):
            app.controls["a"].value = value
            await asyncio.sleep(0.01)  # faster than the debounce, like held arrow keys
        assert app.status.value == "computing…" and app.redraws == 1
        await asyncio.sleep(0.4)

    asyncio.run(presses())
    assert calls == [1.0, 3.5] and app.redraws == 2 and app.summary == "a = 3.5"
    assert app.status.value == ""


def test_changes_further_apart_than_the_debounce_each_redraw():
    import asyncio

    app, calls = _toy_app(debounce=0.02)

    async def presses():
        for value in (2.0, 3.0):
            app.controls["a"].value = value
            await asyncio.sleep(0.2)

    asyncio.run(presses())
    assert calls == [1.0, 2.0, 3.0]


def test_a_failing_redraw_in_a_kernel_says_so_in_the_status_line():
    import asyncio

    app, _ = _toy_app(debounce=0.01)
    app.draw = lambda a: 1 / 0

    async def press():
        app.controls["a"].value = 2.0
        await asyncio.sleep(0.1)

    asyncio.run(press())
    assert app.status.value.startswith("error: division by zero")


def test_the_displayed_app_carries_its_initial_figure_for_pages_without_a_kernel():
    """The MIME bundle has the widget view (live kernels), the initial figure as PNG (the
    HTML book, GitHub: a static page shows what the controls draw) and the summary as
    text, not a widget repr; later changes do not alter the stored initial picture."""
    app, _ = _toy_app(debounce=0)
    first = app.png
    app.controls["a"].value = 4.0
    bundle = app._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    assert bundle["image/png"] == first != app.png
    assert bundle["text/plain"] == "interactive figure (initial: a = 1.0)"


def test_monte_carlo_app_reads_the_table_and_moves_the_allowance():
    rng = np.random.default_rng(0)
    speeds = [10.0, 20.0, 30.0]
    table = {("B", "zero"): {"linear": rng.uniform(0, 1, (3, 8)),
                             "local": rng.uniform(0, 1, (3, 8))},
             ("B", "static"): {"linear": rng.uniform(0, 0.2, (3, 8)),
                               "local": rng.uniform(0, 0.2, (3, 8))}}
    app = apps.monte_carlo_app(speeds, table)
    ip = table[("B", "zero")]["local"]
    p = (ip > 0.33).mean(axis=1)
    assert f"largest {p.max():.2f} at {speeds[int(np.argmax(p))]:g} m/s" in app.summary
    app.controls["allowance"].value = 0.9
    p = (ip > 0.9).mean(axis=1)
    assert f"P(IP > 0.90) largest {p.max():.2f}" in app.summary
    app.controls["ics"].value = "static"
    assert "static ICs" in app.summary and app.redraws == 3
    assert app.controls["road"].options == ("B",)


def test_vehicle_app_runs_every_choice_and_says_what_it_computed():
    """Every choice redraws; its line is the run's own impact factor (a pair meeting from
    both ends included), or where a braking vehicle stopped."""
    from vbi.studies.paper import vehicles_until_clear

    app = apps.vehicle_app()
    assert "IP = " in app.summary and ", gap 10 m," in app.summary  # a pair: the gap counts
    case = load_case("table2")
    for choice, (names, directions, lanes) in apps.VEHICLE_CHOICES.items():
        count = app.redraws
        app.controls["vehicles"].value = choice
        assert app.redraws == count + 1 or choice == "half-car + half-car", choice
        gap = 10.0 if len(names) > 1 else 0.0  # one vehicle has no gap (refused)
        r = simulate(case, vehicles=names, directions=directions, seed_offsets=lanes,
                     spacing=gap,
                     t_end=vehicles_until_clear(case, names, gap, directions),
                     model="local", ics="static", road="B")
        assert f"IP = {r.summary()['impact_factor']:.3f}" in app.summary, choice
        assert (", gap 10 m," in app.summary) == ("+" in choice)
    app.controls["vehicles"].value = "half-car"
    app.controls["accel"].value = -7.0
    assert "vehicle 1 stops 16.1 m past its end of the beam: no impact factor" in app.summary
    app.controls["accel"].value = 0.0
    app.controls["road"].value = "none"  # smooth: the road's part of the IP is gone
    t_end = vehicles_until_clear(case, ["half-car"])
    smooth = simulate(case, vehicles=["half-car"], t_end=t_end, model="local", ics="static",
                      road="none").summary()["impact_factor"]
    assert "road none" in app.summary and f"IP = {smooth:.3f}" in app.summary
