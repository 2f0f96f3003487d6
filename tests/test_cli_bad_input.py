"""Bad input to every sub-command: one line ``swarmdes: error: ...`` naming the file,
line or value, exit status 2, no traceback and no half-written output."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from swarmdes.cli import main
from swarmdes.des import Automaton, Event
from swarmdes.des.errors import FormatError
from swarmdes.des.formats import write_model, write_wmod

#: Keeps a run short should a check ever let it start.
FAST = ["--backend", "kinematic", "--controller", "pid", "--max-time", "1"]


def machine(name: str = "M") -> Automaton:
    return Automaton(
        name,
        ("idle", "busy"),
        (Event("start"), Event("done", False)),
        (("idle", "start", "busy"), ("busy", "done", "idle")),
        "idle",
        frozenset({"idle"}),
    )


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``main(argv)`` as the shell sees it: argparse errors exit through SystemExit."""
    try:
        code = main(argv)
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else 1
    out, err = capsys.readouterr()
    return code, out, err


def assert_bad(
    argv: list[str], capsys: pytest.CaptureFixture[str], *fragments: str, code: int = 2
) -> str:
    got, _out, err = run(argv, capsys)
    assert got == code, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("swarmdes: error: "), err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, err
    return err


@pytest.fixture
def model(tmp_path: Path) -> Path:
    path = tmp_path / "m.json"
    write_model(machine(), path)
    return path


@pytest.fixture
def two_components(tmp_path: Path) -> Path:
    path = tmp_path / "two.wmod"
    write_wmod(path, [("PLANT", machine("P")), ("SPEC", machine("S"))])
    return path


def leftovers(directory: Path) -> list[str]:
    return [p.name for p in directory.iterdir() if p.name.endswith(".tmp")]


# --- output files ---------------------------------------------------------------------


@pytest.mark.parametrize("out", ["d.gen", "d.json", "d.wmod"])
def test_output_that_is_a_directory_is_named(
    out: str, model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / out).mkdir()
    target = str(tmp_path / out)
    err = assert_bad(["convert", str(model), target], capsys, f"{target}: Is a directory")
    assert ".tmp" not in err
    err = assert_bad(["compose", str(model), "-o", target], capsys, f"{target}: Is a directory")
    assert leftovers(tmp_path) == []


def test_output_under_a_file_is_named(
    model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = str(model / "x.gen")
    err = assert_bad(["convert", str(model), target], capsys, f"{model}: Not a directory")
    assert ".tmp" not in err


def test_atomic_write_names_the_target_not_its_temporary_file(tmp_path: Path) -> None:
    (tmp_path / "d.gen").mkdir()
    with pytest.raises(IsADirectoryError) as info:
        write_model(machine(), tmp_path / "d.gen")
    assert info.value.filename == str(tmp_path / "d.gen")
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("engine", ["python", "auto"])
def test_draw_into_a_directory(
    engine: str, model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "d.svg").mkdir()
    target = str(tmp_path / "d.svg")
    assert_bad(
        ["draw", str(model), "-o", target, "--engine", engine], capsys, f"{target}: Is a directory"
    )
    assert leftovers(tmp_path) == []


def test_supcon_checks_its_output_before_synthesis(
    model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nodir"
    assert_bad(
        ["supcon", "--plant", str(model), "-o", str(missing / "s.gen")],
        capsys,
        f"{missing}: No such directory",
    )
    assert_bad(["supcon", "--plant", str(model), "-o", "s.xyz"], capsys, "s.xyz", "'.xyz'")


def test_recover_checks_outputs_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    dot = tmp_path / "rbts.dot"
    # Not recoverable, so no supervisor would be written: the bad name is still an error.
    assert_bad(
        ["recover", "--estimate", "16", "--supervisor-out", str(tmp_path / "s.xyz")],
        capsys,
        "s.xyz",
        "unknown model format",
    )
    assert_bad(
        [
            "recover",
            "--estimate",
            "1,2",
            "--estimate",
            "1,6",
            "--dot",
            str(dot),
            "--supervisor-out",
            str(tmp_path / "s.xyz"),
        ],
        capsys,
        "s.xyz",
    )
    assert list(tmp_path.iterdir()) == []  # no DOT of the first estimate either


def test_simulate_checks_out_before_running(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nodir"
    assert_bad(
        ["simulate", *FAST, "--out", str(missing / "run.json")],
        capsys,
        f"{missing}: No such directory",
    )


# --- model files ----------------------------------------------------------------------


def test_fsm_non_ascii_digit_is_a_format_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.fsm"
    path.write_text("\u00b3\n\ns0\t1\t0\n", encoding="utf-8")
    assert_bad(["info", str(path)], capsys, f"{path}:1:", "'\u00b3'")
    path.write_text("1\n\ns0\t1\t\u00b2\n", encoding="utf-8")
    assert_bad(["info", str(path)], capsys, f"{path}:3:", "'\u00b2'")


def test_gen_malformed_end_tag_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.gen"
    path.write_text('<Generator name="g">\n<Alphabet> a </Alpha\nbet>\n', encoding="utf-8")
    assert_bad(["info", str(path)], capsys, f"{path}:2: malformed end tag </Alpha>")


def test_wmod_without_components(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "empty.wmod"
    write_wmod(path, [])
    for argv in (
        ["info", str(path)],
        ["convert", str(path), str(tmp_path / "x.gen")],
        ["compose", str(path), "-o", str(tmp_path / "x.gen")],
    ):
        assert_bad(argv, capsys, f"{path}: the module has no components")
    assert not (tmp_path / "x.gen").exists()


def test_one_automaton_expected_rejects_a_multi_component_wmod(
    two_components: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """stack and codegen used to take the first component silently."""
    for argv in (
        ["stack", "--nominal", str(two_components)],
        ["stack", "--regroup", str(two_components)],
        ["codegen", str(two_components), "-o", str(tmp_path / "c")],
        ["codegen", "paper:regroup", "-o", str(tmp_path / "c"), "--plant", str(two_components)],
    ):
        assert_bad(argv, capsys, f"{two_components}: holds 2 components ('P', 'S')")
    assert not (tmp_path / "c").exists()


def test_stack_regroup_must_be_a_strategy_or_a_model_file(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert_bad(["stack", "--regroup", "bogus"], capsys, "--regroup bogus: not 'wait', 'reverse'")


def test_codegen_unknown_paper_plant(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert_bad(
        ["codegen", "paper:regroup", "-o", str(tmp_path / "c"), "--plant", "paper:bogus"],
        capsys,
        "unknown paper plant 'paper:bogus'",
    )


# --- estimates ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("1,,2", "empty zone number in '1,,2'"),
        ("1,", "empty zone number in '1,'"),
        (",1", "empty zone number in ',1'"),
        ("1_2", "'1_2' is not a zone number"),
        ("\uff11", "'\uff11' is not a zone number"),
        ("1\n2", "'1\\n2' is not a zone number"),
    ],
)
@pytest.mark.parametrize("command", ["recover", "stack", "eventsim", "export-mission"])
def test_estimate_typos_are_errors(
    command: str, text: str, fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    extra = ["--format", "gen", "-o", str(tmp_path / "x")] if command == "export-mission" else []
    assert_bad([command, "--estimate", text, *extra], capsys, fragment)
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("command", ["stack", "eventsim"])
def test_estimate_errors_name_the_option(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert_bad([command, "--estimate", "1,13"], capsys, "--estimate 1,13: zone 13 is the OR zone")


def test_estimates_file_errors_name_file_and_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = tmp_path / "est.txt"
    f.write_text("# header\n1,2\n\n13\n")
    assert_bad(["recover", "--estimates-file", str(f)], capsys, f"{f}:4: zone 13 is the OR zone")
    f.write_bytes(b"1,2\n\xff\xfe\n")
    assert_bad(["recover", "--estimates-file", str(f)], capsys, f"{f}:2: invalid UTF-8 byte 0xff")
    f.write_text("# nothing here\n\n")
    assert_bad(
        ["recover", "--estimate", "1,2", "--estimates-file", str(f)],
        capsys,
        f"{f}: no estimate in the file",
    )


def test_estimates_file_garbage_via_subprocess(tmp_path: Path) -> None:
    f = tmp_path / "est.bin"
    f.write_bytes(bytes(range(256)) * 4)
    out = subprocess.run(
        [sys.executable, "-m", "swarmdes.cli", "recover", "--estimates-file", str(f)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert out.stderr.startswith(f"swarmdes: error: {f}:") and out.stderr.count("\n") == 1
    assert "Traceback" not in out.stderr


# --- command-line options (argparse) --------------------------------------------------


def test_argparse_errors_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert_bad(
        ["recover", "--engine", "bogus"],
        capsys,
        "swarmdes: error: recover: argument --engine: invalid choice: 'bogus'",
    )
    assert_bad(["compose", "m.gen"], capsys, "compose: the following arguments are required")
    assert_bad(["simulate", *FAST, "--drones", "1.5"], capsys, "invalid int value: '1.5'")
    assert_bad(["bogus"], capsys, "invalid choice: 'bogus'")


@pytest.mark.parametrize(
    "argv",
    [
        ["recover", "--estimate", "1", "--select", "random", "--seed", "-1"],
        ["simulate", *FAST, "--seed", "-1"],
        ["eventsim", "--estimate", "1,2", "--seed", "-1"],
        ["reproduce", *FAST, "--trial", "4", "--no-report", "--quiet", "--seed", "-1"],
    ],
)
def test_negative_seed_is_rejected(
    argv: list[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """random.Random(-1) is random.Random(1): a negative seed would silently repeat a run."""
    monkeypatch.chdir(tmp_path)
    assert_bad(argv, capsys, "argument --seed: must be >= 0, got -1")
    assert list(tmp_path.iterdir()) == []


# --- map files ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        (b"\xff\xfe", "cannot read map: invalid UTF-8 byte 0xff"),
        (b"name = 5\n", "name must be a string, got 5"),
        (b"a = " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested too deeply"),
    ],
)
def test_bad_map_file(
    content: bytes, fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    m = tmp_path / "m.toml"
    m.write_bytes(content)
    assert_bad(["recover", "--map", str(m), "--estimate", "1"], capsys, f"{m}: ", fragment)


def test_paper_supervisors_on_another_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The paper's estimates that do not fit the map are left out (they used to fail
    with 'zone 11 is outside the 3 x 3 map')."""
    m = tmp_path / "m.toml"
    m.write_text("rows = 3\ncols = 3\nor_zone = 5\nunsafe_zones = []\n")
    code, out, err = run(
        ["export-mission", "--format", "json", "-o", str(tmp_path / "e"), "--map", str(m)],
        capsys,
    )
    assert code == 0, err
    assert "S_primary_1_2 " in out and "S_primary_1_6_11" not in out


# --- scenario specs (simulate --spec) ------------------------------------------------


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        (b"estimate = 1\n", "estimate=1 must be a list of zones"),
        (b'estimate = ["1", "2"]\n', "zone '1' is not a zone number"),
        (b"start = 1.0\n", "start=1.0 must be an integer"),
        (b"lost_drone = 1.5\n", "lost_drone=1.5 must be an integer"),
        (b'lost_drone = "a"\n', "lost_drone='a' must be an integer"),
        (b"map = 5\n", "map=5 must be a table of map keys"),
        (b'gui = "no"\n', "gui='no' must be true or false"),
        (b"seed = -1\n", "seed=-1 must be >= 0"),
        (b'seed = "abc"\n', "seed='abc' must be an integer"),
        (b"name = 5\n", "name=5 must be a string"),
        (b"unsafe_drift_mps2 = nan\n", "unsafe_drift_mps2=nan must be a finite number"),
        (b"\xff", "cannot read: invalid UTF-8 byte 0xff"),
    ],
)
def test_bad_scenario_spec(
    content: bytes, fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "s.toml"
    spec.write_bytes(content)
    assert_bad(["simulate", "--spec", str(spec), *FAST], capsys, f"{spec}: ", fragment)


def test_bad_scenario_json_top_level(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "s.json"
    spec.write_text("[1]\n")
    assert_bad(["simulate", "--spec", str(spec), *FAST], capsys, f"{spec}: a scenario holds")


def test_simulate_map_applies_over_a_spec_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--map with --spec was ignored silently; now it replaces the spec's map (here
    one whose OR zone is the spec's estimate's zone 1, so the run is refused)."""
    spec = tmp_path / "s.toml"
    spec.write_text('estimate = [1, 2]\nbackend = "kinematic"\ncontroller = "pid"\n')
    m = tmp_path / "m.toml"
    m.write_text("rows = 1\ncols = 3\nor_zone = 1\nunsafe_zones = []\n")
    assert_bad(
        ["simulate", "--spec", str(spec), "--map", str(m), *FAST],
        capsys,
        "zone 1 is the OR zone",
    )


def test_run_file_that_is_not_utf8_is_a_format_error(tmp_path: Path) -> None:
    from swarmdes.sim.record import RunResult

    path = tmp_path / "run.json"
    path.write_bytes(b"\xff\xfe")
    with pytest.raises(FormatError, match="invalid UTF-8 byte 0xff"):
        RunResult.load(path)


# --- campaigns and stores -------------------------------------------------------------

CAMPAIGN = """\
[campaign]
name = "t"
[base]
backend = "kinematic"
controller = "pid"
max_time_s = 2.0
"""


def test_campaign_spec_bad_bytes_and_negative_seed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "c.toml"
    store = str(tmp_path / "s.sqlite")
    spec.write_bytes(b"\xff")
    assert_bad(
        ["campaign", "--spec", str(spec), "--store", store, "--dry-run"],
        capsys,
        f"{spec}: cannot read campaign: invalid UTF-8 byte 0xff",
    )
    spec.write_text(CAMPAIGN + "[sweep]\nseed = [0, -1]\n")
    assert_bad(
        ["campaign", "--spec", str(spec), "--store", store, "--dry-run"],
        capsys,
        f"{spec}: sweep.seed=-1 must be >= 0",
    )
    assert not Path(store).exists()


def test_store_paths(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "c.toml"
    spec.write_text(CAMPAIGN)
    directory = tmp_path / "d.sqlite"
    directory.mkdir()
    for argv in (
        ["campaign", "--spec", str(spec), "--store", str(directory), "--dry-run"],
        ["campaign", "--spec", str(spec), "--store", str(directory), "--quiet"],
        ["campaign-report", "--store", str(directory)],
    ):
        assert_bad(argv, capsys, f"store {directory} is a directory")
    missing = tmp_path / "nodir" / "s.sqlite"
    assert_bad(
        ["campaign", "--spec", str(spec), "--store", str(missing), "--dry-run"],
        capsys,
        f"store {missing}: directory {missing.parent} does not exist",
    )
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    code, out, err = run(
        ["campaign", "--spec", str(spec), "--store", str(empty), "--dry-run"], capsys
    )
    assert code == 0 and "1 to run" in out, err
    assert_bad(["campaign-report", "--store", str(empty)], capsys, f"store {empty} is empty")


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["compose", "m.json", "-o", ""], "-o/--output"),
        (["info", ""], "FILE"),
        (["simulate", *FAST, "--out", ""], "--out"),
        (["reproduce", *FAST, "--trial", "4", "--no-report", "--out", ""], "--out"),
        (["recover", "--estimate", "1", "--map", ""], "--map"),
        (["campaign", "--spec", "", "--store", "s.sqlite"], "--spec"),
    ],
)
def test_empty_path_is_an_error(
    argv: list[str],
    option: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """An unset shell variable (-o "$OUT") used to write into the current directory
    (reproduce) or to skip the output silently (simulate --out)."""
    monkeypatch.chdir(tmp_path)
    assert_bad(argv, capsys, f"argument {option}: empty path")
    assert list(tmp_path.iterdir()) == []


# --- hostile values in spec files and modules -------------------------------------------

HUGE = "1" + "0" * 400  # a TOML integer far past the float range (and 4,300 digits stay refused)


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        # math.isfinite(10**400) raises OverflowError: these ended in a traceback
        (f"zone_size_m = {HUGE}\n", "zone_size_m=<an integer of about 400 digits> must be"),
        (f"max_time_s = {HUGE}\n", "max_time_s=<an integer of about 400 digits> must be"),
        (f"drones = {HUGE}\n", "<an integer of about 400 digits> drones at swarm_spacing_m"),
        (
            "[[losses]]\nestimate = [1, 2]\nstart = 1\n"
            f"[[losses]]\nestimate = [2, 3]\nstart = 2\nfault_time_s = {HUGE}\n",
            "fault_time_s=<an integer of about 400 digits> must be a finite number",
        ),
        (
            f'relaxed = "subset"\nestimate = [1, 2]\nstart = 1\n[prior]\n1 = {HUGE}\n',
            "zone 1 has probability <an integer of about 400 digits>, not a number",
        ),
        # Python's True is an int: a bool where a number goes is refused by name
        ("zone_size_m = true\n", "zone_size_m=True must be a finite number"),
        ("drones = true\n", "drones=True must be a positive integer"),
        ('zone_size_m = "3"\n', "zone_size_m='3' must be a finite number"),
        ("zone_size_m = [3]\n", "zone_size_m=[3] must be a finite number"),
        ("max_time_s = inf\n", "max_time_s=inf must be a finite number"),
        ("estimate = {a = 1}\n", "must be a list of zones"),
        ("a = 1\na = 2\n", "malformed TOML"),
        ("x = " + "[" * 3000 + "]" * 3000 + "\n", "malformed TOML"),
    ],
)
def test_hostile_scenario_values(
    content: str, fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text(content)
    assert_bad(["simulate", "--spec", str(spec), *FAST], capsys, fragment)


@pytest.mark.parametrize(
    ("sweep", "fragment"),
    [
        (f"fault_time_s = [{HUGE}]\n", "sweep.fault_time_s=<an integer of about 400 digits>"),
        ("seed = [1, 1]\n", "sweep.seed lists 1 twice"),
        ("estimate = [[1, 2], [1, 2]]\n", "sweep.estimate lists [1, 2] twice"),
        ("cruise_speed_mps = [true]\n", "cruise_speed_mps=True must be a finite number"),
        ("lost_count = [true]\n", "sweep.lost_count=True must be an integer"),
    ],
)
def test_hostile_campaign_values(
    sweep: str, fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "c.toml"
    spec.write_text(CAMPAIGN + "[sweep]\n" + sweep)
    store = tmp_path / "s.sqlite"
    assert_bad(
        ["campaign", "--spec", str(spec), "--store", str(store), "--dry-run"], capsys, fragment
    )
    assert not store.exists()


def test_a_long_sweep_is_refused_without_pairwise_checks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the duplicate check compared every pair of values: 120,000 seeds took minutes
    # before max_runs refused them; a set makes it linear (the bound is ~20x the need)
    import time

    spec = tmp_path / "c.toml"
    spec.write_text(CAMPAIGN + "[sweep]\nseed = [" + ", ".join(map(str, range(120_000))) + "]\n")
    t0 = time.process_time()
    assert_bad(
        ["campaign", "--spec", str(spec), "--store", str(tmp_path / "s.sqlite"), "--dry-run"],
        capsys,
        "expands to more than campaign.max_runs = 100000 runs",
    )
    assert time.process_time() - t0 < 20.0


def _module(body: str) -> str:
    return (
        '<?xml version="1.0"?>\n<Module Name="m" xmlns="http://waters.sourceforge.net/xsd/module">'
        '<EventDeclList><EventDecl Kind="CONTROLLABLE" Name="a"/></EventDeclList>'
        f"<ComponentList>{body}</ComponentList></Module>\n"
    )


_PLANT = (
    '<SimpleComponent Kind="PLANT" Name="P"><Graph><NodeList>'
    '<SimpleNode Name="s" Initial="true"/></NodeList><EdgeList>'
    '<Edge Source="s" Target="s"><LabelBlock><SimpleIdentifier Name="a"/></LabelBlock>'
    "<GuardActionBlock><Guards>{guard}</Guards></GuardActionBlock></Edge>"
    "</EdgeList></Graph></SimpleComponent>"
)


@pytest.mark.parametrize("command", ["info", "compose", "supcon"])
@pytest.mark.parametrize(
    ("guard", "fragment"),
    [
        # 3,000 nested negations: a RecursionError traceback
        (
            '<UnaryExpression Operator="-">' * 3000
            + '<IntConstant Value="1"/>'
            + "</UnaryExpression>" * 3000,
            "elements nested more than 200 deep",
        ),
        (
            '<BinaryExpression Operator="/"><IntConstant Value="1"/><IntConstant Value="0"/>'
            "</BinaryExpression>",
            "division by zero (1 / 0)",
        ),
    ],
)
def test_hostile_modules_in_every_command(
    command: str, guard: str, fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.wmod"
    path.write_text(_module(_PLANT.format(guard=guard)))
    argv = {
        "info": ["info", str(path)],
        "compose": ["compose", str(path), "-o", str(tmp_path / "out.json")],
        "supcon": [
            "supcon",
            "--plant",
            str(path),
            "--spec",
            str(path),
            "-o",
            str(tmp_path / "s.json"),
        ],
    }[command]
    assert_bad(argv, capsys, f"{path}:", fragment)
    assert not (tmp_path / "out.json").exists() and not (tmp_path / "s.json").exists()
