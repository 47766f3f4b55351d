"""The figures: titles with the flight condition, commands, the start-up transient clipped and
marked, no figure of a channel that does not adapt, the overview page. Synthetic timeseries, no
JSBSim."""
import numpy as np
import pandas as pd
import pytest

from acrc_jsb.control.signals import ADAPTIVE_COLUMNS, BASE_COLUMNS
from acrc_jsb.outputs import plotting

CONDITION = "3000 m, 95 km/h (designed at 200 m, 120 km/h)"
DT_S, DURATION_S = 0.1, 20.0


def synthetic_run(adaptive=True, offset=0.0, throttle_adapts=False):
    """A timeseries with every contract column: a -28 deg/s pitch-rate spike in the first second,
    then a slow response; the throttle's increment zero unless ``throttle_adapts``."""
    t = np.arange(0.0, DURATION_S + DT_S / 2, DT_S)
    df = pd.DataFrame({c: np.zeros_like(t) for c in BASE_COLUMNS + (ADAPTIVE_COLUMNS if adaptive else ())})
    slow = np.sin(2 * np.pi * t / DURATION_S)
    spike = np.where(t < 1.0, -28.0 * np.sin(np.pi * t), 0.0)
    df["time_s"] = t
    df["altitude_cmd_m"] = 3000.0
    df["altitude_m"] = 3000.0 - 5.0 * slow - offset
    df["altitude_error_m"] = df.altitude_cmd_m - df.altitude_m
    df["airspeed_cmd_kmh"] = 95.0
    df["airspeed_kmh"] = 95.0 + slow
    df["pitch_rate_degps"] = spike + 0.5 * slow
    df["pitch_deg"] = 9.0 + slow
    df["pitch_cmd_deg"] = 10.0 + slow + offset          # each controller's own inner command
    df["bank_deg"] = 0.3 * slow
    df["bank_cmd_deg"] = 0.2 * slow + offset
    if adaptive:
        df["u_ad_elevator_deg"] = -2.0 * (1 - np.exp(-t))
        df["adaptive_param_norm"] = 0.05 * (1 - np.exp(-t))
        df["model_error_altitude_m"] = slow
        df["matched_error_elevator_deg"] = 0.1 * slow
        if throttle_adapts:
            df["u_ad_throttle_norm"] = 0.01 * slow
    return df


def runs(**kw):
    return {"baseline": synthetic_run(adaptive=False), "acrc": synthetic_run(offset=0.1, **kw),
            "nn": synthetic_run(offset=0.2, **kw)}


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """save_all's figures by file name, kept open instead of written (drawn once for the module)."""
    figures = {}

    def keep(fig, path):
        figures[path.name] = fig
        return path.name

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plotting, "_save", keep)
        names = plotting.save_all(runs(), tmp_path_factory.mktemp("figures"), "case2", condition=CONDITION)
    yield names, figures
    for fig in figures.values():
        plotting.close(fig)


def _title(fig):
    return fig._suptitle.get_text() if fig._suptitle is not None else fig.axes[0].get_title()


def _texts(ax):
    return " ".join(t.get_text() for t in ax.texts)


def test_every_title_names_the_scenario_and_the_condition(drawn):
    names, figures = drawn
    assert names[0] == "overview.png" and set(names) == set(figures)
    for name, fig in figures.items():
        assert _title(fig).startswith(f"case2: {CONDITION}: "), name
    assert _title(figures["pitch_rate.png"]) == f"case2: {CONDITION}: pitch rate"
    assert plotting.figure_title("case2", "", "pitch_rate") == "case2: pitch rate"


@pytest.mark.parametrize("stem,column", [("pitch", "pitch_cmd_deg"), ("bank", "bank_cmd_deg")])
def test_pitch_and_bank_draw_each_controllers_command(drawn, stem, column):
    _, figures = drawn
    ax = figures[f"{stem}.png"].axes[0]
    commands = {ln.get_label(): ln for ln in ax.lines if ln.get_label().endswith(" command")}
    assert set(commands) == {"baseline command", "ACRC (Chebyshev) command", "neural network command"}
    ref = runs()
    np.testing.assert_allclose(commands["ACRC (Chebyshev) command"].get_ydata(), ref["acrc"][column])


def test_a_command_shared_by_every_controller_is_drawn_once(drawn):
    _, figures = drawn
    labels = [ln.get_label() for ln in figures["altitude.png"].axes[0].lines]
    assert labels.count("command") == 1 and not any(lab.endswith(" command") for lab in labels)


def test_the_start_up_transient_is_clipped_and_marked(drawn):
    _, figures = drawn
    ax = figures["pitch_rate.png"].axes[0]
    lo, hi = ax.get_ylim()
    late = runs()["acrc"].query("time_s >= @plotting.STARTUP_S").pitch_rate_degps
    assert lo > -5.0 and lo <= late.min() and hi >= late.max()      # scaled by the part after 2 s
    note = _texts(ax)
    lowest = min(df.pitch_rate_degps.min() for df in runs().values())
    assert lowest < -27.0 and f"{lowest:.3g} to" in note and "clipped" in note and "deg/s" in note
    assert any(ln.get_marker() == "v" and ln.get_ydata()[0] == lo for ln in ax.lines)    # on the bottom edge
    assert ax.patches                                                                     # the start-up shaded


def test_a_figure_the_transient_does_not_dominate_is_autoscaled(drawn):
    _, figures = drawn
    ax = figures["altitude.png"].axes[0]
    assert "clipped" not in _texts(ax)
    lo, hi = ax.get_ylim()
    alt = runs()["baseline"].altitude_m
    assert lo <= alt.min() and hi >= alt.max()


def test_steady_limits():
    t = np.linspace(0.0, 10.0, 1001)
    calm = np.sin(t)
    assert plotting.steady_limits([(t, calm)]) is None                          # nothing to clip
    lo, hi = plotting.steady_limits([(t, np.where(t < 1.0, -30.0, calm))])
    assert -1.5 < lo < -1.0 and 1.0 < hi < 1.5
    assert plotting.steady_limits([(t[t < 1.0], calm[t < 1.0])]) is None          # nothing after the start-up


def test_a_channel_that_does_not_adapt_has_no_figure(drawn):
    names, _ = drawn
    assert "adaptive_throttle.png" not in names and "adaptive_elevator.png" in names
    assert not plotting.adapts({"acrc": synthetic_run()}, "u_ad_throttle_norm")
    assert plotting.adapts({"acrc": synthetic_run(throttle_adapts=True)}, "u_ad_throttle_norm")


def test_the_overview_has_its_six_panels_and_one_legend(drawn):
    _, figures = drawn
    fig = figures["overview.png"]
    labels = [ax.get_ylabel() for ax in fig.axes]
    for word in ("altitude error", "airspeed", "angle of attack", "elevator", "increment", "parameter norm"):
        assert any(word in lab for lab in labels), word
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"baseline", "ACRC (Chebyshev)", "neural network", "command"} <= set(legend)


def test_a_baseline_only_overview_says_there_is_no_adaptive_controller():
    fig = plotting.overview_figure({"baseline": synthetic_run(adaptive=False)}, "case1: overview")
    try:
        assert "no adaptive controller" in _texts(fig.axes[4])
    finally:
        plotting.close(fig)


def test_save_all_writes_the_png_files(tmp_path):
    names = plotting.save_all({"acrc": synthetic_run(throttle_adapts=True)}, tmp_path, "case2", condition=CONDITION)
    assert (tmp_path / "overview.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.glob("*.png")) == sorted(names)
    expected = ["overview"] + [r[0] for r in plotting.RESPONSES] + [a[0] for a in plotting.ADAPTIVE]
    assert names == [f"{stem}.png" for stem in expected]          # a throttle that adapts has its figure
