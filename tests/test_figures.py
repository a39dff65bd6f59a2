"""runner-drake figures / map / diagram / --replay: every output exists and
says what it should."""

import shutil
import subprocess
import sys

import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.figures import FIGURES
from runner_drake.recovery_map import robust_limit_from_rows


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "runner_drake.cli", *args],
                          capture_output=True, text=True, timeout=900)


def test_figures_quick_writes_every_paper_figure(tmp_path):
    done = _cli("figures", "--quick", "--out", str(tmp_path), "--quiet")
    assert done.returncode == 0, done.stderr
    for key, name in FIGURES.items():
        path = tmp_path / name
        assert path.is_file(), key
        assert path.stat().st_size > 20_000, f"{name} looks empty"
    assert set(FIGURES) == {"fig05", "fig07", "fig09", "fig17", "fig19", "fig20",
                            "fig21", "fig23", "fig24", "fig24_outcomes"}


def test_robust_limit_from_rows():
    def row(f, ph, status):
        return dict(force=f, phase=ph, status=status)
    rows = [row(50, 0, "recovered"), row(50, .5, "upright"), row(100, 0, "recovered"),
            row(100, .5, "fell"), row(150, 0, "recovered"), row(150, .5, "recovered")]
    # 150 N passes everywhere but 100 N does not: the robust limit is 50 N.
    assert robust_limit_from_rows(rows, [0, .5]) == 50
    assert robust_limit_from_rows([row(50, 0, "fell")], [0]) == 0.0


def test_map_draws_the_heat_map(tmp_path):
    done = _cli("map", "--out", str(tmp_path), "--forces", "60,200", "--phases", "2",
                "--set", "push.start=0.5", "--set", "sweep.after=0.4", "--json", "--quiet")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "recovery_map.png").stat().st_size > 20_000
    assert '"robust_limits"' in done.stdout and '"tipping_force_spread"' in done.stdout
    rows = (tmp_path / "results.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 2 * 2 * 2          # header + forces x phases x reflex


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz (dot) is missing: the README test command installs it")
def test_diagram_svg_reads_like_the_papers_model(tmp_path):
    out = tmp_path / "diagram.svg"
    done = _cli("diagram", "--out", str(out))
    assert done.returncode == 0, done.stderr
    svg = out.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    for module in ("longitudinal_trot_control", "lateral_movement_signal_generation",
                   "amplitude_calculation", "state_estimation", "hopf_network",
                   "reflex_trigger", "lateral_step_planner", "plant"):
        assert module in svg, module


def test_diagram_dot_without_graphviz(tmp_path):
    out = tmp_path / "diagram.dot"
    done = _cli("diagram", "--out", str(out), "--no-reflex")
    assert done.returncode == 0, done.stderr
    text = out.read_text()
    assert text.startswith("digraph") and "longitudinal_trot_control" in text
    assert "lateral_movement_signal_generation" not in text
    bad = _cli("diagram", "--out", str(tmp_path / "d.txt"))
    assert bad.returncode == 2 and "suffix" in bad.stderr


def test_diagram_draws_the_blocks_by_default_and_the_fused_system_on_request(tmp_path):
    blocks, fused = tmp_path / "blocks.dot", tmp_path / "fused.dot"
    assert _cli("diagram", "--out", str(blocks)).returncode == 0
    assert _cli("diagram", "--fused", "--out", str(fused)).returncode == 0
    blocks, fused = blocks.read_text(), fused.read_text()
    assert "reflex_trigger" in blocks and "fused_controller" not in blocks
    assert "fused_controller" in fused and "reflex_trigger" not in fused


def test_replay_html_opens_offline(tmp_path):
    from runner_drake.visual import simulate_with_replay
    s = with_overrides(Scenario(), **{"push.enabled": True, "push.start": 0.3,
                                      "simulation.sim_time": 0.8})
    html = tmp_path / "replay.html"
    result = simulate_with_replay(s, html)
    text = html.read_text()
    assert result.summary["replay"] == str(html)
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:500].lower()
    assert "src=\"http" not in text and "src='http" not in text    # nothing fetched
    assert len(text) > 500_000                                      # meshcat inlined
    # The CoM ball and the push arrow are in the recorded scene (msgpack,
    # base64 in the page).
    import base64
    import re
    decoded = b"".join(base64.b64decode(b + "=" * (-len(b) % 4))
                       for b in re.findall(r"[A-Za-z0-9+/=]{2000,}", text))
    assert b"replay/push" in decoded and b"replay/com" in decoded


def test_the_map_states_what_its_grid_can_tell():
    from runner_drake.recovery_map import limit_text

    def row(f, ph, status):
        return dict(force=f, phase=ph, status=status)
    assert limit_text([row(100, 0, "fell"), row(200, 0, "fell")], [0]) == "below 100 N"
    assert limit_text([row(100, 0, "recovered"), row(200, 0, "upright")], [0]) == \
        "at least 200 N"
    assert limit_text([row(100, 0, "recovered"), row(200, 0, "fell")], [0]) == "100 N"


def test_the_map_draws_its_limit_at_the_limit_and_phases_over_a_cycle(tmp_path, monkeypatch):
    """The robust-limit line sits at the force it names; the phase axis is
    [0, 1); the panel title says the limit."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from runner_drake.config import Scenario
    from runner_drake.recovery_map import plot_map
    rows = [dict(force=f, phase=ph, status="recovered" if f < 250 else "fell", reflex=False,
                 strategy="", direction_deg=0.0) for f in (100.0, 200.0, 300.0)
            for ph in (0.0, 0.5)]
    captured = {}
    real = plt.Figure.savefig

    def keep(fig, *args, **kwargs):
        captured["fig"] = fig
        return real(fig, *args, **kwargs)
    monkeypatch.setattr(plt.Figure, "savefig", keep)
    limits = plot_map(rows, Scenario(), tmp_path / "map.png")
    assert limits == {"no reflex, 0 deg": "200 N"}
    ax = captured["fig"].axes[0]
    assert [line.get_ydata()[0] for line in ax.get_lines()] == [200.0]
    assert ax.get_xlim() == (0.0, 1.0)
    assert "robust limit 200 N" in ax.get_title()


def test_quick_figures_say_so(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from runner_drake.figures import _save
    for quick in (True, False):
        fig, _ = plt.subplots()
        _save(fig, tmp_path, "fig05", quick)
        assert any("quick mode" in t.get_text() for t in fig.texts) is quick
