"""The command line: listings, one-line errors with exit code 2, the reproduce job."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vbi.cli import main


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vbi", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_help_exits_zero_and_names_the_subcommands():
    out = run("--help")
    assert out.returncode == 0
    for command in ("cases", "simulate", "sweep", "reproduce"):
        assert command in out.stdout


def test_cases_lists_the_four_cases():
    out = run("cases")
    assert out.returncode == 0
    names = [line.split()[0] for line in out.stdout.splitlines()]
    assert names == ["table2", "moving-force", "moving-mass", "moving-oscillator"]


def test_cases_show_prints_units_and_sources(capsys):
    assert main(["cases", "table2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    row = next(line for line in lines if line.startswith("k4 "))
    assert "4.6e+06" in row and "N/m" in row and "Table 2" in row
    assert len(lines) == 23


@pytest.mark.parametrize(("args", "needle"), [
    (["simulate", "table2", "--set", "m1=-5"], "'m1'"),
    (["simulate", "table2", "--set", "P_ratio=1.2"], "'P_ratio'"),
    (["simulate", "table2", "--set", "wheels=4"], "unknown parameter 'wheels'"),
    (["simulate", "table2", "--set", "V"], "NAME=VALUE"),
    (["simulate", "table2", "--set", "V=fast"], "'V'"),
    (["simulate", "table2", "--dt", "0"], "--dt "),
    (["simulate", "table2", "--model", "softening"], "unknown model 'softening'"),
    (["simulate", "bridge"], "unknown case 'bridge'"),
    (["simulate", "table2", "--road", "Z"], "unknown road class 'Z'"),
    (["simulate", "table2", "--modes", "0"], "--modes "),
    (["sweep", "table2", "--param", "V", "--values=-5:5:5"], "'V'"),
    (["sweep", "table2", "--param", "V"], "one --values per --param"),
    (["simulate", "table2", "--no-such-flag"], "unrecognized arguments"),
])
def test_bad_input_exits_2_with_one_line_and_no_traceback(args, needle):
    out = run(*args)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert needle in lines[0]
    assert "Traceback" not in out.stderr


def test_console_script_is_installed():
    script = Path(sys.executable).parent / "vbi"
    if not script.exists():
        pytest.skip("vbi is not installed as a package in this interpreter")
    out = subprocess.run([str(script), "cases"], capture_output=True, text=True)
    assert out.returncode == 0 and "table2" in out.stdout


@pytest.mark.parametrize("folder", ["notebooks", "notebokos"])
def test_reproduce_without_notebooks_exits_2_and_leaves_the_report(tmp_path, folder):
    """A missing or empty folder of notebooks is bad input: one line, exit 2, and the
    report that is there (the committed reference) is not overwritten."""
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "REPORT.md").write_text("the old report\n")
    out = run("reproduce", "--notebooks", folder, cwd=tmp_path)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and folder in out.stderr
    assert (tmp_path / "REPORT.md").read_text() == "the old report\n"


def _notebook(cells):
    return {"cells": [{"cell_type": "code", "metadata": {}, "source": src, "outputs": [],
                       "execution_count": None} for src in cells],
            "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                        "language": "python"}},
            "nbformat": 4, "nbformat_minor": 5}


def test_reproduce_executes_copies_and_writes_figures(tmp_path):
    pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    nbdir = tmp_path / "notebooks"
    nbdir.mkdir()
    source = json.dumps(_notebook([
        "import matplotlib.pyplot as plt\nfrom vbi.teach import figures\n"
        "fig, ax = plt.subplots()\nax.plot([0, 1], [0, 1])\n"
        "print(figures.reproducing(), figures.save(fig, 'line').name)",
    ]))
    (nbdir / "demo.ipynb").write_text(source)
    out = run("reproduce", cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert (tmp_path / "figures" / "line.png").stat().st_size > 0
    assert (nbdir / "demo.ipynb").read_text() == source  # the committed notebook is untouched
    executed = json.loads((tmp_path / "build" / "notebooks" / "demo.ipynb").read_text())
    assert "".join(executed["cells"][0]["outputs"][0]["text"]) == "True line.png\n"
    assert "| demo.ipynb | ok |" in (tmp_path / "REPORT.md").read_text()


def test_reproduce_fails_when_a_notebook_fails(tmp_path):
    pytest.importorskip("nbclient")
    nbdir = tmp_path / "notebooks"
    nbdir.mkdir()
    (nbdir / "bad.ipynb").write_text(json.dumps(_notebook(["1 / 0"])))
    out = run("reproduce", cwd=tmp_path)
    assert out.returncode == 1
    assert "FAILED" in (tmp_path / "REPORT.md").read_text()


def test_sweep_prints_one_json_row_per_run_and_writes_csv(tmp_path):
    path = tmp_path / "sweep.csv"
    out = run("sweep", "moving-oscillator", "--param", "kappa", "--values", "0.5,2",
              "--seeds", "1", "--json", "--csv", str(path))
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert [r["kappa"] for r in rows] == [0.5, 2.0]
    assert all("dd_mid_peak" in r for r in rows)
    assert path.read_text().splitlines()[0].startswith("kappa,")


def test_sweep_until_clear_gives_the_monte_carlo_table_of_the_notebook():
    """`vbi sweep ... --seeds K --until-clear` is notebook 11's table: the same impact
    factors as vbi.studies.paper.monte_carlo, run for run."""
    from vbi.studies.paper import monte_carlo

    out = run("sweep", "table2", "--param", "V", "--values", "20,50", "--road", "C",
              "--ics", "static", "--seeds", "2", "--until-clear", "--json")
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    got = {(r["V"], r["seed"]): r["impact_factor"] for r in rows}
    table = monte_carlo([20.0, 50.0], 2, settings=(("C", "static"),),
                        models=("local",))[("C", "static")]["local"]
    for i, V in enumerate((20.0, 50.0)):
        for seed in (0, 1):
            assert got[(V, seed)] == pytest.approx(table[i, seed], rel=1e-12)
    for bad in (["table2", "--until-clear", "--t-end", "2"],
                ["moving-mass", "--until-clear"]):
        out = run("sweep", *bad, "--param", "V", "--values", "10")
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, out.stderr


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.floats(allow_nan=False, width=32), st.integers(-10**6, 10**6),
                          st.sampled_from(["-inf", "inf", "nan", "-nan", "-1e0", "-.5"])),
                min_size=1, max_size=5),
       st.sampled_from(["--accel", "--direction", "--speeds", "--seed-offsets", "--approach",
                        "--values"]))
def test_a_negative_number_or_list_after_an_option_is_its_value(values, option):
    """``--accel -2,-2`` (not only ``--accel=-2,-2``): argparse would read any text that
    starts with '-' and is not ``-2`` or ``-2.5`` as an option ("expected one argument")."""
    from vbi.cli import build_parser

    text = ",".join(str(v) for v in values)
    head = ["sweep", "table2", "--param", "V"] if option == "--values" else ["simulate", "table2"]
    args = build_parser().parse_args([*head, option, text])
    dest = {"--direction": "directions", "--seed-offsets": "seed_offsets"}.get(option,
                                                                            option[2:])
    got = getattr(args, dest)
    assert (got[0] if option == "--values" else got) == text


def test_the_report_is_written_like_any_output_file(tmp_path):
    """``--report`` is checked before any notebook runs and written as ``--csv`` is: a
    link writes through onto the file it names, ``-`` is standard output, a folder is
    refused at once."""
    pytest.importorskip("nbclient")
    nbdir = tmp_path / "notebooks"
    nbdir.mkdir()
    (nbdir / "one.ipynb").write_text(json.dumps(_notebook(["print(1)"])))
    (tmp_path / "kept.md").write_text("old\n")
    (tmp_path / "link.md").symlink_to("kept.md")
    assert run("reproduce", "--report", "link.md", cwd=tmp_path).returncode == 0
    assert (tmp_path / "link.md").is_symlink()
    assert "| one.ipynb | ok |" in (tmp_path / "kept.md").read_text()
    out = run("reproduce", "--report", "-", cwd=tmp_path)
    assert out.returncode == 0 and "| one.ipynb | ok |" in out.stdout
    (tmp_path / "folder").mkdir()
    executed = (tmp_path / "build" / "notebooks" / "one.ipynb").stat().st_mtime_ns
    out = run("reproduce", "--report", "folder", cwd=tmp_path)
    assert out.returncode == 2 and "--report folder: is a folder" in out.stderr
    assert (tmp_path / "build" / "notebooks" / "one.ipynb").stat().st_mtime_ns == executed
