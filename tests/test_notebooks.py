"""The notebooks run top to bottom, with short simulations, and draw their figures.

Each notebook runs in a fresh kernel with RUNNER_DRAKE_QUICK=1 (the variable
that ``runner_drake.running_as_test()`` reads), so it takes its short runs.
A cell that raises fails the test (nbclient raises ``CellExecutionError``).
Each notebook declares below how many figures it draws in that mode; the
test counts the PNG images it displays, in the cells' outputs and in the
outputs of any ipywidgets Output widget (``interact`` draws there), so a plot
that silently draws nothing, or a figure cell that is dropped, fails.
"""

import base64
from pathlib import Path

import pytest

from runner_drake import TEST_ENVIRONMENT_VARIABLE

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK_DIR = Path(__file__).parent.parent / "notebooks"

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def run_notebook(name: str, *, figures: int, tmp_path: Path, monkeypatch) -> None:
    """Execute notebooks/<name>.ipynb as the test suite and check its figures."""
    monkeypatch.setenv(TEST_ENVIRONMENT_VARIABLE, "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    book = nbformat.read(NOTEBOOK_DIR / f"{name}.ipynb", as_version=4)
    # The stored widget state holds the images of the last interactive run:
    # drop it so only this run's images are counted.
    book.metadata.pop("widgets", None)
    # The kernel talks over Unix sockets in tmp_path, not TCP ports: a free
    # port picked for it could be taken by another test's server (or
    # kernel) before the kernel binds it, and the client then waits forever.
    from jupyter_client.manager import KernelManager
    km = KernelManager(kernel_name="python3", transport="ipc", ip=str(tmp_path / "kernel"))
    client = nbclient.NotebookClient(book, km=km, timeout=600,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError if a cell raises

    cell_outputs = [o for c in book.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    errors = [o for o in cell_outputs if o.get("output_type") == "error"]
    assert not errors, f"{name}: {[e.get('ename') for e in errors]}"

    widget_states = book.metadata.get("widgets", {}).get(
        "application/vnd.jupyter.widget-state+json", {}).get("state", {})
    widget_outputs = [o for w in widget_states.values()
                      for o in w.get("state", {}).get("outputs", [])]
    images = [o["data"]["image/png"] for o in cell_outputs + widget_outputs
              if "image/png" in o.get("data", {})]
    per_cell = [sum("image/png" in o.get("data", {}) for o in c.get("outputs", []))
                for c in book.cells if c.cell_type == "code"]
    assert len(images) == figures, (
        f"{name} drew {len(images)} images, expected {figures} "
        f"(per code cell {per_cell}, in widgets {len(images) - sum(per_cell)})")
    for png in images:
        data = base64.b64decode(png if isinstance(png, str) else "".join(png))
        assert data.startswith(PNG_SIGNATURE) and len(data) > 1000, f"{name}: an empty or broken image"


# One line per notebook: its name and the number of figures it draws under test.
NOTEBOOKS = [
    pytest.param("01_cpg_network", 2, id="01_cpg_network"),  # the trot; LM synchronisation
    pytest.param("02_lateral_impact", 2, id="02_lateral_impact"),  # roll/pitch/acc; CoG/ZMP/CoP
    pytest.param("03_sweeps_map_limits", 2, id="03_sweeps_map_limits"),  # sweep; recovery map
    pytest.param("04_parameters", 2, id="04_parameters"),  # interact's push; the threshold loop (1 run)
]


def test_every_notebook_is_tested():
    on_disk = sorted(p.stem for p in NOTEBOOK_DIR.glob("*.ipynb"))
    assert on_disk == [p.values[0] for p in NOTEBOOKS]


@pytest.mark.parametrize("name, figures", NOTEBOOKS)
def test_notebook_runs(name, figures, tmp_path, monkeypatch):
    run_notebook(name, figures=figures, tmp_path=tmp_path, monkeypatch=monkeypatch)
