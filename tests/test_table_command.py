"""``chemotaxis table KIND`` and ``chemotaxis compact``: help for every kind, and every
bad input refused in one line that names the option and what it allows (exit 2)."""

import subprocess
import sys

import pytest

from experiments.cli import main

KINDS = ("campaign", "light", "firing", "screen")


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_answers_help(kind, capsys):
    assert main(["table", kind, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: chemotaxis table {kind}") and "FOLDER" in out


def test_the_table_command_lists_its_kinds(capsys):
    assert main(["table", "--help"]) == 0
    out = capsys.readouterr().out
    assert all(kind in out for kind in KINDS)
    assert main(["table"]) == 2
    assert "KIND" in capsys.readouterr().err


@pytest.mark.parametrize("argv, named", [
    (["campaign"], "give at least one FOLDER, or --compare A B, or --versus A B"),
    (["campaign", "a", "--compare", "b", "c"], "give FOLDERs or a pair"),
    (["campaign", "a", "--lag", "0"], "argument --lag: got '0', allowed a time > 0 (T0)"),
    (["campaign", "a", "--need", "1.5"], "argument --need: got '1.5', allowed an integer >= 1"),
    (["campaign", "a", "--step", "nan"], "argument --step: got 'nan', allowed a time > 0"),
    (["campaign", "a", "--n-blocks", "x"], "argument --n-blocks: got 'x', allowed an integer"),
    (["light", "dark", "lit"], "the following arguments are required: --t-on"),
    (["light", "dark", "--t-on", "10"], "give the dark ensemble and at least one lit one"),
    (["light", "d", "l", "--t-on", "-1"], "argument --t-on: got '-1', allowed a time >= 0 (T0)"),
    (["light", "d", "l", "--t-on", "1", "--and", "x", "d2", "l2"],
     "--and: got 'x' first, allowed the set's t_on"),
    (["light", "d", "l", "--t-on", "1", "--and", "4", "d2"], "--and: got 1 folders, allowed 2"),
    (["light", "d", "l", "--t-on", "1", "--settle", "-2"], "argument --settle: got '-2'"),
    (["firing", "a", "--every", "0"], "argument --every: got '0', allowed an integer >= 1"),
    (["firing", "a", "--offset", "-1"], "argument --offset: got '-1', allowed an integer >= 0"),
    (["firing", "a", "--window", "inf"], "argument --window: got 'inf', allowed a time > 0"),
    (["screen"], "the following arguments are required: FOLDER"),
    (["screen", "a", "--window", "-5"], "argument --window: got '-5', allowed a time > 0"),
    (["histogram", "a"], "argument KIND: invalid choice: 'histogram'"),
])
def test_a_bad_usage_is_one_line_naming_the_option(argv, named, capsys):
    assert main(["table", *argv]) == 2
    err = capsys.readouterr().err
    assert named in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, named", [
    (["campaign", "MISSING"], "parameter 'folder' = "),
    (["firing", "MISSING", "--every", "2", "--offset", "2"],
     "parameter 'offset' = 2 is invalid: allowed an integer 0 <= offset < every = 2"),
    (["light", "MISSING", "MISSING", "--t-on", "1"], "parameter 'folder' = "),
    (["screen", "MISSING"], "MISSING"),
    (["campaign", "MISSING", "--assembled-fraction", "2"],
     "parameter 'assembled_fraction' = 2.0 is invalid: allowed a fraction 0 < value <= 1"),
])
def test_a_bad_value_is_one_line_naming_the_parameter(argv, named, capsys, tmp_path):
    argv = [str(tmp_path / a) if a == "MISSING" else a for a in argv]
    assert main(["table", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("chemotaxis: bad input: ") and named in err
    assert len(err.strip().splitlines()) == 1


def test_the_top_level_help_names_the_new_commands_without_importing_analysis():
    code = ("import sys; from experiments.cli import build_parser; "
            "text = build_parser().format_help(); "
            "assert 'table' in text and 'compact' in text, text; "
            "assert not any(m.startswith('analysis') for m in sys.modules), 'analysis imported'")
    subprocess.run([sys.executable, "-c", code], check=True)
