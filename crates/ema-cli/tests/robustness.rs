//! Robustness of the `ema` binary: every bad input is refused with one readable line and a
//! non-zero exit, no run hangs, no output file is ever left truncated, the default and the
//! fixed-step methods agree, and the same input gives the same bytes.
//!
//! [`CASES`] is the list of bad inputs; [`bad_inputs_are_refused_with_one_line_each`] runs each
//! through the real binary, asserts its exit code and message, and renders the table of
//! docs/robustness.md. With `EMA_WRITE_DOCS=1` it writes the table; otherwise it asserts that
//! the committed table is what it would write, so the document cannot go stale.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ema_solver::integrate::SolverError;
use ema_system::{
    EmaError, EmaParameters, Method, Metrics, NoTrace, Scenario, SimulationOptions, run_scenario,
};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A file a case needs, created in the case's directory before it runs.
#[derive(Clone, Copy)]
enum Content {
    /// Text, written as is.
    Text(&'static str),
    /// Raw bytes.
    Bytes(&'static [u8]),
    /// A valid profile header followed by this many rows (streamed to disk).
    ProfileRows(usize),
    /// A symbolic link to this path (relative to the link).
    Link(&'static str),
    /// A FIFO (named pipe) that nobody writes to.
    Fifo,
}

/// One bad input: the arguments, the files it reads, what it must give.
struct Case {
    /// What is wrong, for the table.
    what: &'static str,
    /// The arguments after `ema`, separated by single spaces (no argument holds a space);
    /// paths are relative to the case's directory.
    command: &'static str,
    /// Files to create first.
    files: &'static [(&'static str, Content)],
    /// Expected exit code: 1 for every refusal of ours, 2 for clap's usage errors.
    code: i32,
    /// Substrings the first stderr line must contain.
    expect: &'static [&'static str],
    /// The message holds timing-dependent numbers (the time at which a wall-clock budget
    /// ran out): they are masked in the table.
    volatile: bool,
}

const fn case(what: &'static str, command: &'static str, expect: &'static [&'static str]) -> Case {
    Case {
        what,
        command,
        files: &[],
        code: 1,
        expect,
        volatile: false,
    }
}

const fn with_files(
    what: &'static str,
    files: &'static [(&'static str, Content)],
    command: &'static str,
    expect: &'static [&'static str],
) -> Case {
    Case {
        what,
        command,
        files,
        code: 1,
        expect,
        volatile: false,
    }
}

use Content::{Bytes, Fifo, Link, ProfileRows, Text};

const HEADER: &str = "time_s,rod_position_command_mm\n";

/// The bad inputs.
const CASES: &[Case] = &[
    // ---- parameters through --set -------------------------------------------------------
    case(
        "zero mass",
        "simulate --scenario step --set structure.nut_mass=0",
        &["structure.nut_mass", "= 0", "finite and > 0 kg"],
    ),
    case(
        "negative mass",
        "params --set structure.rod_mass=-3",
        &["structure.rod_mass", "= -3", "> 0 kg"],
    ),
    case(
        "negative inertia",
        "params --set motor.rotor_inertia=-1e-3",
        &["motor.rotor_inertia", "-0.001", "kg·m²"],
    ),
    case(
        "zero contact stiffness",
        "params --set prsm.contact_stiffness=0",
        &["prsm.contact_stiffness", "> 0 N/m"],
    ),
    case(
        "negative structural stiffness",
        "params --set structure.transmission_stiffness=-1e7",
        &["structure.transmission_stiffness", "-1e7", "N/m"],
    ),
    case(
        "zero lead",
        "params --set prsm.lead=0",
        &["prsm.lead", "> 0 m"],
    ),
    case(
        "negative gear ratio",
        "params --set gear.ratio=-3.33",
        &["gear.ratio", "-3.33"],
    ),
    case(
        "zero efficiency",
        "params --set gear.efficiency=0",
        &["gear.efficiency", "(0, 1]"],
    ),
    case(
        "efficiency above 1",
        "params --set gear.efficiency=1.2",
        &["gear.efficiency", "1.2", "(0, 1]"],
    ),
    case(
        "c < |d|",
        "params --set prsm.load_friction_d=0.1",
        &["prsm.load_friction_d", "0.1", "|d| <= c = 0.08"],
    ),
    case(
        "negative clearance",
        "params --set prsm.clearance=-1e-6",
        &["prsm.clearance", "-1e-6", ">= 0 m"],
    ),
    case(
        "negative damping",
        "params --set prsm.contact_damping=-1",
        &["prsm.contact_damping", ">= 0 N·s/m"],
    ),
    case(
        "zero current limit",
        "params --set controller.current_limit=0",
        &["controller.current_limit", "> 0 A"],
    ),
    case(
        "negative voltage limit",
        "params --set controller.voltage_limit=-250",
        &["controller.voltage_limit", "> 0 V"],
    ),
    case(
        "filter cut-off 0",
        "params --set controller.force_filter_hz=0",
        &["controller.force_filter_hz", "> 0 Hz"],
    ),
    case(
        "NaN",
        "params --set prsm.clearance=nan",
        &["prsm.clearance", "NaN", "finite"],
    ),
    case(
        "infinity",
        "params --set structure.rod_mass=inf",
        &["structure.rod_mass", "inf", "finite"],
    ),
    case(
        "overflowing number",
        "params --set gear.ratio=1e400",
        &["gear.ratio", "inf", "finite"],
    ),
    case(
        "-inf force",
        "params --set load.external_force=-inf",
        &["load.external_force", "-inf", "finite"],
    ),
    case(
        "misspelt key",
        "params --set prsm.clearence=1e-5",
        &["prsm.clearence", "did you mean `prsm.clearance`"],
    ),
    case(
        "key without its section",
        "params --set nut_mass=3",
        &["did you mean `structure.nut_mass`"],
    ),
    case(
        "unknown key, nothing close",
        "params --set foo=1",
        &["unknown parameter `foo`", "SECTION.FIELD"],
    ),
    case(
        "no `=`",
        "params --set prsm.clearance",
        &["expected KEY=VALUE"],
    ),
    case(
        "no value",
        "params --set prsm.clearance=",
        &["no value after `=`"],
    ),
    case("no key", "params --set =3", &["key before `=` is empty"]),
    case(
        "text for a number",
        "params --set structure.nut_mass=heavy",
        &["structure.nut_mass", "takes a number, not a string"],
    ),
    case(
        "number for a boolean",
        "params --set controller.force_feedback=3",
        &["controller.force_feedback", "takes true or false"],
    ),
    case(
        "unknown choice",
        "params --set controller.position_sensor=hall",
        &["hall", "expected `motor` or `lvdt`"],
    ),
    case(
        "array for a number",
        "params --set structure.nut_mass=[1,2]",
        &["structure.nut_mass", "not an array"],
    ),
    // ---- parameter files ------------------------------------------------------------------
    with_files(
        "malformed TOML",
        &[("syntax.toml", Text("[prsm]\nclearance = = 3\n"))],
        "params --config syntax.toml",
        &["syntax.toml", "line 2, column 13", "invalid TOML"],
    ),
    with_files(
        "unclosed table header",
        &[("header.toml", Text("[prsm\nlead = 0.002\n"))],
        "modes --config header.toml",
        &["header.toml", "line 1", "invalid TOML"],
    ),
    with_files(
        "duplicate key",
        &[("twice.toml", Text("[prsm]\nlead = 0.002\nlead = 0.003\n"))],
        "params --config twice.toml",
        &["twice.toml", "line 3", "duplicate key"],
    ),
    with_files(
        "misspelt key in a file",
        &[(
            "typo.toml",
            Text("[prsm]\nlead = 0.002\nclearence = 1e-5\n"),
        )],
        "params --config typo.toml",
        &[
            "typo.toml",
            "line 3, column 1",
            "did you mean `prsm.clearance`",
        ],
    ),
    with_files(
        "out of range in a file",
        &[(
            "range.toml",
            Text("[structure]\nnut_mass = 1\n\n[prsm]\nclearance = -1\n"),
        )],
        "params --config range.toml",
        &["range.toml", "line 5", "prsm.clearance", ">= 0 m"],
    ),
    with_files(
        "wrong type in a file",
        &[("type.toml", Text("[prsm]\nlead = \"two\"\n"))],
        "params --config type.toml",
        &["type.toml", "line 2", "takes a number, not a string"],
    ),
    with_files(
        "unknown choice in a file",
        &[(
            "sensor.toml",
            Text("[controller]\nposition_sensor = \"hall\"\n"),
        )],
        "params --config sensor.toml",
        &["sensor.toml", "line 2", "hall"],
    ),
    with_files(
        "key outside its section",
        &[("top.toml", Text("clearance = 1e-5\n"))],
        "params --config top.toml",
        &["top.toml", "line 1", "did you mean `prsm.clearance`"],
    ),
    with_files(
        "section given a value",
        &[("section.toml", Text("prsm = 3\n"))],
        "params --config section.toml",
        &["`prsm` is a section"],
    ),
    with_files(
        "c < |d| across the file and the defaults",
        &[("friction.toml", Text("[prsm]\nload_friction_c = 0.01\n"))],
        "params --config friction.toml",
        &["friction.toml", "prsm.load_friction_d", "|d| <= c = 0.01"],
    ),
    with_files(
        "binary file",
        &[("binary.toml", Bytes(b"[prsm]\nlead = \xff\xfe\n"))],
        "params --config binary.toml",
        &["binary.toml", "line 2", "not UTF-8"],
    ),
    case(
        "missing file",
        "params --config absent.toml",
        &["absent.toml", "No such file"],
    ),
    case(
        "a directory",
        "params --config .",
        &["parameter file .", "directory"],
    ),
    // ---- command profiles -----------------------------------------------------------------
    case(
        "missing profile",
        "simulate --scenario profile --profile absent.csv",
        &["absent.csv", "No such file"],
    ),
    with_files(
        "wrong header (metres)",
        &[("metres.csv", Text("time_s,position_m\n0,0\n1,0.001\n"))],
        "simulate --scenario profile --profile metres.csv",
        &["metres.csv", "line 1", "command in mm"],
    ),
    with_files(
        "no header",
        &[("noheader.csv", Text("0,0\n1,1\n"))],
        "simulate --scenario profile --profile noheader.csv",
        &["noheader.csv", "line 1", "header must be two columns"],
    ),
    with_files(
        "extra column",
        &[(
            "extra.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1,2,3\n"),
        )],
        "simulate --scenario profile --profile extra.csv",
        &["extra.csv", "line 3", "expected 2 columns", "found 3"],
    ),
    with_files(
        "missing column",
        &[(
            "short.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1\n"),
        )],
        "simulate --scenario profile --profile short.csv",
        &["short.csv", "line 3", "found 1"],
    ),
    with_files(
        "non-numeric cell",
        &[(
            "text.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1,x\n"),
        )],
        "simulate --scenario profile --profile text.csv",
        &["text.csv", "line 3", "command `x` is not a number"],
    ),
    with_files(
        "NaN cell",
        &[(
            "nan.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1,NaN\n"),
        )],
        "simulate --scenario profile --profile nan.csv",
        &["nan.csv", "line 3", "not finite"],
    ),
    with_files(
        "infinite time",
        &[(
            "inf.csv",
            Text("time_s,rod_position_command_mm\n0,0\ninf,1\n"),
        )],
        "simulate --scenario profile --profile inf.csv",
        &["inf.csv", "line 3", "time `inf` is not finite"],
    ),
    with_files(
        "time going back",
        &[(
            "back.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1,1\n0.5,2\n"),
        )],
        "simulate --scenario profile --profile back.csv",
        &["back.csv", "line 4", "does not increase"],
    ),
    with_files(
        "repeated time",
        &[(
            "same.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1,1\n1,2\n"),
        )],
        "simulate --scenario profile --profile same.csv",
        &["same.csv", "line 4", "does not increase"],
    ),
    with_files(
        "one row",
        &[("one.csv", Text("time_s,rod_position_command_mm\n0,0\n"))],
        "simulate --scenario profile --profile one.csv",
        &["one.csv", "at least two data rows, found 1"],
    ),
    with_files(
        "header only",
        &[("header.csv", Text(HEADER))],
        "simulate --scenario profile --profile header.csv",
        &["header.csv", "found 0"],
    ),
    with_files(
        "empty file",
        &[("empty.csv", Text(""))],
        "simulate --scenario profile --profile empty.csv",
        &["empty.csv", "the file is empty"],
    ),
    with_files(
        "binary file",
        &[(
            "binary.csv",
            Bytes(b"time_s,rod_position_command_mm\n0,0\n\xff\xfe,1\n"),
        )],
        "simulate --scenario profile --profile binary.csv",
        &["binary.csv", "line 3", "not UTF-8"],
    ),
    with_files(
        "times in ms (40 000 s)",
        &[(
            "ms.csv",
            Text("time_s,rod_position_command_mm\n0,0\n40000,1\n"),
        )],
        "simulate --scenario profile --profile ms.csv",
        &["profile end time", "40000 s", "at most 10000 s"],
    ),
    with_files(
        "all times before the start",
        &[(
            "past.csv",
            Text("time_s,rod_position_command_mm\n-2,0\n-1,1\n"),
        )],
        "simulate --scenario profile --profile past.csv",
        &["profile end time", "-1 s", "> 0 s"],
    ),
    with_files(
        "2 000 000 rows (25 MB)",
        &[("huge.csv", ProfileRows(2_000_000))],
        "simulate --scenario profile --profile huge.csv",
        &["huge.csv", "line 1000002", "more than 1000000 data rows"],
    ),
    // ---- solver budgets and failures --------------------------------------------------------
    case(
        "step budget",
        "simulate --scenario step --max-steps 10",
        &[
            "step budget of 10 steps exceeded",
            "raise the budget with --max-steps",
        ],
    ),
    Case {
        volatile: true,
        ..case(
            "wall-clock budget",
            "simulate --scenario profile --time-limit 0.001",
            &["wall-clock budget of 0.001 s exceeded", "--time-limit"],
        )
    },
    case(
        "fixed step too large: diverges",
        "simulate --scenario step --method rk4 --fixed-step 1e-3",
        &["`--fixed-step` = 0.001 s", "RK4 is unstable beyond it"],
    ),
    case(
        "fixed step too small for the budget",
        "simulate --scenario step --method rk4 --fixed-step 1e-9",
        &["step budget of 50000000 steps exceeded at t = 0 s"],
    ),
    case(
        "tolerances below round-off",
        "simulate --scenario step --rtol 1e-300 --atol 1e-300",
        &[
            "step size underflow at t = ",
            "the error is dominated by state `",
            "loosen --rtol/--atol",
        ],
    ),
    case(
        "1 g nut on a 1e12 N/m contact, small budget, explicit method",
        "simulate --scenario step --method adaptive --set structure.nut_mass=1e-3 --set prsm.contact_stiffness=1e12 --max-steps 20000",
        &["step budget of 20000 steps exceeded"],
    ),
    case(
        "zero step budget",
        "simulate --scenario step --max-steps 0",
        &["`--max-steps` = 0", ">= 1"],
    ),
    case(
        "negative time limit",
        "simulate --scenario step --time-limit -1",
        &["`--time-limit` = -1", "> 0 s"],
    ),
    case(
        "zero time limit",
        "simulate --scenario step --time-limit 0",
        &["`--time-limit` = 0"],
    ),
    case(
        "zero relative tolerance",
        "simulate --scenario step --rtol 0",
        &["`--rtol` = 0", "finite and > 0"],
    ),
    case(
        "negative absolute tolerance",
        "simulate --scenario step --atol -1e-9",
        &["`--atol` = -1e-9"],
    ),
    case(
        "negative fixed step",
        "simulate --scenario step --method rk4 --fixed-step -1",
        &["`--fixed-step` = -1"],
    ),
    case(
        "unknown method",
        "simulate --scenario step --method euler",
        &[
            "`--method` = euler",
            "auto | adaptive | trbdf2 | rosenbrock | rk4 | ros2",
        ],
    ),
    case(
        "unknown scenario",
        "simulate --scenario ramp",
        &["`scenario` = ramp", "step | profile"],
    ),
    // ---- output files -----------------------------------------------------------------------
    case(
        "missing output directory",
        "simulate --scenario step --out no/such/dir/out.csv",
        &[
            "no/such/dir/out.csv",
            "directory no/such/dir does not exist",
        ],
    ),
    case(
        "output is a directory",
        "simulate --scenario step --out .",
        &["is a directory"],
    ),
    with_files(
        "output under a file",
        &[("plain.txt", Text("not a directory"))],
        "simulate --scenario step --out plain.txt/out.csv",
        &["plain.txt is not a directory"],
    ),
    case(
        "unwritable directory",
        "simulate --scenario step --out /sys/ema-out.csv",
        &[
            "/sys/ema-out.csv",
            "cannot create a file in /sys",
            "Permission denied",
        ],
    ),
    // ---- bode -------------------------------------------------------------------------------
    case(
        "unknown output",
        "bode --input position_command --output speed",
        &["`--output` = speed", "rod_position | surface_position"],
    ),
    case(
        "unknown input",
        "bode --input force --output rod_position",
        &["`--input` = force", "position_command | external_force"],
    ),
    case(
        "f_min ≥ f_max",
        "bode --input position_command --output rod_position --f-min 10 --f-max 1",
        &["invalid frequency range [10 Hz, 1 Hz]", "0 < f_min < f_max"],
    ),
    case(
        "f_min = 0",
        "bode --input position_command --output rod_position --f-min 0",
        &["invalid frequency range [0 Hz, 100 Hz]"],
    ),
    case(
        "negative f_min",
        "bode --input position_command --output rod_position --f-min -1",
        &["invalid frequency range [-1 Hz, 100 Hz]"],
    ),
    case(
        "zero points",
        "bode --input position_command --output rod_position --points 0",
        &["`--points` = 0", "2 to 100000"],
    ),
    case(
        "a billion points",
        "bode --input position_command --output rod_position --points 1000000000",
        &["`--points` = 1000000000"],
    ),
    case(
        "negative frequency",
        "bode --input position_command --output rod_position --frequencies -1,2",
        &["invalid frequency -1 Hz", "from 0 to 1e12 Hz"],
    ),
    case(
        "NaN frequency",
        "bode --input position_command --output rod_position --frequencies nan",
        &["invalid frequency NaN Hz"],
    ),
    // ---- sweep ------------------------------------------------------------------------------
    case(
        "values not numbers",
        "sweep --param prsm.clearance --values a,b --scenario step",
        &["values of prsm.clearance", "`a` is not one"],
    ),
    case(
        "range without a count",
        "sweep --param prsm.clearance --values lin:1e-6:1e-5 --scenario step",
        &["lin:START:STOP:COUNT"],
    ),
    case(
        "range of one point",
        "sweep --param prsm.clearance --values lin:0:1e-5:1 --scenario step",
        &["COUNT between 2 and 100000"],
    ),
    case(
        "log range from 0",
        "sweep --param prsm.clearance --values log:0:1e-5:5 --scenario step",
        &["log ranges need START > 0"],
    ),
    case(
        "misspelt swept key",
        "sweep --param prsm.clearence --values 1e-5 --scenario step",
        &["did you mean `prsm.clearance`"],
    ),
    case(
        "swept key not a number",
        "sweep --param controller.position_sensor --values 1 --scenario step",
        &["controller.position_sensor", "is not a number"],
    ),
    case(
        "unknown sweep scenario",
        "sweep --param prsm.clearance --values 1e-5 --scenario ramp",
        &["step | profile | modes"],
    ),
    case(
        "every value out of range",
        "sweep --param prsm.clearance --values -1,-2 --scenario step --quiet",
        &[
            "prsm.clearance=-1",
            "value 1 of 2 is refused, so the sweep is not started",
            ">= 0 m",
        ],
    ),
    case(
        "ten million points",
        "sweep --param prsm.clearance --values lin:0:1e-5:100000 --param2 structure.nut_mass --values2 lin:1:3:100 --scenario step",
        &["10000000", "at most 100000 runs"],
    ),
    case(
        "zero threads",
        "sweep --param prsm.clearance --values 1e-5 --scenario step --threads 0",
        &["`--threads` = 0", "1 to 1024"],
    ),
    // ---- data loss: an output that is an input of the same run --------------------------------
    with_files(
        "output is the parameter file",
        &[("p.toml", Text("[prsm]\nclearance = 1e-5\n"))],
        "simulate --scenario step --config p.toml --out p.toml",
        &[
            "p.toml: is the parameter file p.toml",
            "refusing to overwrite",
        ],
    ),
    with_files(
        "output is the parameter file, spelt another way",
        &[("p.toml", Text("[prsm]\nclearance = 1e-5\n"))],
        "simulate --scenario step --config ./p.toml --out p.toml",
        &["is the parameter file ./p.toml"],
    ),
    with_files(
        "output is a link to the parameter file",
        &[
            ("p.toml", Text("[prsm]\nclearance = 1e-5\n")),
            ("link.csv", Link("p.toml")),
        ],
        "simulate --scenario step --config p.toml --out link.csv",
        &["link.csv: is the parameter file p.toml"],
    ),
    with_files(
        "output is the command profile",
        &[("p.csv", Text("time_s,rod_position_command_mm\n0,0\n1,1\n"))],
        "simulate --scenario profile --profile p.csv --out p.csv",
        &[
            "p.csv: is the command profile p.csv",
            "refusing to overwrite",
        ],
    ),
    with_files(
        "report over its parameter file",
        &[("summary.md", Text("[prsm]\nclearance = 1e-5\n"))],
        "report --config summary.md --out-dir .",
        &["summary.md: is the parameter file summary.md"],
    ),
    // ---- every command's output, through the one guarded writer ------------------------------
    with_files(
        "fmu over its parameter file",
        &[("p.toml", Text("[prsm]\n")), ("lib.so", Text("library"))],
        "fmu --config p.toml --library lib.so --out p.toml",
        &[
            "p.toml: is the parameter file p.toml of this run",
            "refusing to overwrite",
        ],
    ),
    with_files(
        "fmu over its shared library",
        &[("lib.so", Text("library"))],
        "fmu --library lib.so --out lib.so",
        &["lib.so: is the shared library lib.so of this run"],
    ),
    with_files(
        "fmu through a link to its parameter file",
        &[
            ("p.toml", Text("[prsm]\n")),
            ("lib.so", Text("library")),
            ("link.fmu", Link("p.toml")),
        ],
        "fmu --config p.toml --library lib.so --out link.fmu",
        &["link.fmu: is the parameter file p.toml"],
    ),
    with_files(
        "fmu over a dangling link",
        &[
            ("lib.so", Text("library")),
            ("dangling.fmu", Link("elsewhere/x.fmu")),
        ],
        "fmu --library lib.so --out dangling.fmu",
        &[
            "dangling.fmu: is a symbolic link to",
            "which does not exist",
            "dangling link",
        ],
    ),
    with_files(
        "fmu over a device",
        &[("lib.so", Text("library"))],
        "fmu --library lib.so --out /dev/null",
        &["/dev/null: exists and is not a regular file: refusing to replace it"],
    ),
    with_files(
        "fmu over a FIFO",
        &[("lib.so", Text("library")), ("pipe.fmu", Fifo)],
        "fmu --library lib.so --out pipe.fmu",
        &["pipe.fmu: exists and is not a regular file"],
    ),
    with_files(
        "simulate over the gust file it names",
        &[("g.csv", Text("time_s,force_n\n0,0\n0.1,100\n"))],
        "simulate --scenario step --fault gust=g.csv@0.1 --out g.csv",
        &["g.csv: is the gust file g.csv of this run"],
    ),
    with_files(
        "simulate over the gust file of a [[fault]] table",
        &[
            ("g.csv", Text("time_s,force_n\n0,0\n0.1,100\n")),
            (
                "f.toml",
                Text("[[fault]]\nkind = \"gust\"\nonset = 0.1\nfile = \"g.csv\"\n"),
            ),
        ],
        "simulate --scenario step --config f.toml --out g.csv",
        &["g.csv: is the gust file g.csv of this run"],
    ),
    with_files(
        "simulate through a link to its gust file",
        &[
            ("g.csv", Text("time_s,force_n\n0,0\n0.1,100\n")),
            ("out.csv", Link("g.csv")),
        ],
        "simulate --scenario step --fault gust=g.csv@0.1 --out out.csv",
        &["out.csv: is the gust file g.csv of this run"],
    ),
    with_files(
        "montecarlo over its tolerance file",
        &[
            (
                "t.toml",
                Text("[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0\nupper = 1e-5\n"),
            ),
            ("mc/samples.csv", Link("../t.toml")),
        ],
        "montecarlo --tolerances t.toml --samples 2 --out mc",
        &["mc/samples.csv: is the tolerance file t.toml of this run"],
    ),
    with_files(
        "montecarlo over its parameter file",
        &[
            (
                "t.toml",
                Text("[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0\nupper = 1e-5\n"),
            ),
            ("mc2/summary.json", Text("[prsm]\n")),
        ],
        "montecarlo --tolerances t.toml --config mc2/summary.json --samples 2 --out mc2",
        &["mc2/summary.json: is the parameter file mc2/summary.json of this run"],
    ),
    with_files(
        "report where figures is a file",
        &[("r/figures", Text("a file"))],
        "report --out-dir r --quiet",
        &[
            "r/figures exists and is not a directory",
            "give another --out-dir",
        ],
    ),
    // ---- no silent input: refused rather than cut, dropped or misread ------------------------
    with_files(
        "tolerance file over 1 MiB",
        &[("big.toml", ProfileRows(150_000))],
        "montecarlo --tolerances big.toml --samples 1",
        &["big.toml", "larger than 1048576 bytes", "refused, not cut"],
    ),
    with_files(
        "two gust tables",
        &[
            ("g1.csv", Text("time_s,force_n\n0,0\n0.1,100\n")),
            ("g2.csv", Text("time_s,force_n\n0,0\n0.1,200\n")),
            (
                "two.toml",
                Text(
                    "[[fault]]\nkind = \"gust\"\nonset = 0.1\nfile = \"g1.csv\"\n[[fault]]\nkind = \"gust\"\nonset = 0.5\nfile = \"g2.csv\"\n",
                ),
            ),
        ],
        "simulate --scenario step --config two.toml",
        &["gust", "each kind at most once per target and run"],
    ),
    with_files(
        "gust file in a unit it does not read",
        &[("lbf.csv", Text("time_s,force_lbf\n0,0\n0.1,100\n"))],
        "simulate --scenario step --fault gust=lbf.csv@0.1",
        &[
            "lbf.csv",
            "column `force_lbf` names a unit that is not read",
            "kn",
        ],
    ),
    case(
        "contact stiffness 1e308",
        "params --set prsm.contact_stiffness=1e308",
        &["prsm.contact_stiffness", "1e308", "from 100 to 1e14 N/m"],
    ),
    case(
        "surface inertia 1e-300",
        "params --set structure.surface_inertia=1e-300",
        &[
            "structure.surface_inertia",
            "1e-300",
            "from 1e-8 to 1e6 kg·m²",
        ],
    ),
    case(
        "rotor inertia 1e-300",
        "params --set motor.rotor_inertia=1e-300",
        &["motor.rotor_inertia", "from 1e-10 to 10 kg·m²"],
    ),
    case(
        "a nut of 100 000 t",
        "params --set structure.nut_mass=1e8",
        &["structure.nut_mass", "from 1e-6 to 1e5 kg"],
    ),
    case(
        "a temperature coefficient that makes the winding resistance negative",
        "params --set thermal.temperature_coefficient=-0.0009 --set thermal.insulation_limit=1200",
        &["thermal.temperature_coefficient", "stays positive"],
    ),
    case(
        "modes sweep to 1e300",
        "sweep --param prsm.contact_stiffness --values log:1e8:1e300:3 --scenario modes",
        &[
            "value 2 of 3 is refused, so the sweep is not started",
            "from 100 to 1e14 N/m",
        ],
    ),
    with_files(
        "uniform tolerance to 1e300",
        &[(
            "wide.toml",
            Text(
                "[\"prsm.contact_stiffness\"]\ndistribution = \"uniform\"\nlower = 1e8\nupper = 1e300\n",
            ),
        )],
        "montecarlo --tolerances wide.toml --samples 2",
        &[
            "tolerance of prsm.contact_stiffness: lower/upper",
            "1e300",
            "the draws reach it",
        ],
    ),
    case(
        "a frequency whose 2πf overflows",
        "bode --input position_command --output rod_position --f-max 1e308",
        &["1e308 Hz", "f_max ≤ 1e12 Hz"],
    ),
    // ---- messages that tell the truth -----------------------------------------------------------
    case(
        "a fault after the end of the run",
        "simulate --scenario step --fault jam@5",
        &[
            "fault jam onset",
            "= 5 s",
            "before the end of the run at 2 s",
            "changes nothing",
        ],
    ),
    case(
        "a bias of zero",
        "simulate --scenario step --fault position_sensor.bias=0@0.5",
        &["position_sensor.bias value", "= 0", "0 changes nothing"],
    ),
    case(
        "a derating to the full limit",
        "simulate --scenario step --fault current_limit.derating=1@0.5",
        &["current_limit.derating value", "= 1", "1 changes nothing"],
    ),
    case(
        "a voltage sag above the limit",
        "simulate --scenario step --fault bus_voltage.sag=1.5@0.5",
        &["bus_voltage.sag value", "= 1.5", "in (0, 1)"],
    ),
    case(
        "a force-sensor bias of 1e12 N",
        "simulate --scenario step --fault force_sensor.bias=1e12@0.5",
        &["force_sensor.bias value", "within ±1e7 N"],
    ),
    case(
        "--param and --param2 the same key",
        "sweep --param prsm.clearance --values 1e-6,2e-6 --param2 prsm.clearance --values2 1e-6 --scenario modes",
        &[
            "--param2 prsm.clearance is --param's key too",
            "two different keys",
        ],
    ),
    case(
        "a section given as a key",
        "params --set prsm=3",
        &[
            "`prsm` is a section, not a parameter",
            "SECTION.FIELD",
            "prsm.nominal_diameter",
        ],
    ),
    with_files(
        "a profile end just over the limit",
        &[(
            "long.csv",
            Text("time_s,rod_position_command_mm\n0,0\n10000.0000001,1\n"),
        )],
        "simulate --scenario profile --profile long.csv",
        &["= 10000.0000001 s", "at most 10000 s"],
    ),
    with_files(
        "every Monte Carlo sample fails",
        &[(
            "huge.toml",
            Text("[\"prsm.clearance\"]\ndistribution = \"normal\"\nsigma = 1e300\n"),
        )],
        "montecarlo --tolerances huge.toml --samples 2 --scenario step",
        &[
            "all 2 samples failed; the first (sample 0)",
            "prsm.clearance",
        ],
    ),
    // ---- inputs that are not regular files (they would block or never end) -------------------
    with_files(
        "FIFO as the parameter file",
        &[("fifo.toml", Fifo)],
        "params --config fifo.toml",
        &[
            "parameter file fifo.toml",
            "a FIFO (named pipe), not a regular file",
        ],
    ),
    with_files(
        "FIFO as the profile",
        &[("fifo.csv", Fifo)],
        "simulate --scenario profile --profile fifo.csv",
        &[
            "command profile fifo.csv",
            "a FIFO (named pipe), not a regular file",
        ],
    ),
    case(
        "device as the parameter file",
        "params --config /dev/zero",
        &["parameter file /dev/zero", "a character device"],
    ),
    case(
        "device as the profile",
        "simulate --scenario profile --profile /dev/null",
        &["command profile /dev/null", "a character device"],
    ),
    // ---- an input the scenario would ignore ---------------------------------------------------
    with_files(
        "profile given to the step scenario",
        &[("p.csv", Text("time_s,rod_position_command_mm\n0,0\n1,1\n"))],
        "simulate --scenario step --profile p.csv",
        &["`--profile` = p.csv", "only with --scenario profile"],
    ),
    // ---- values whose results would not be numbers --------------------------------------------
    with_files(
        "command near the float range",
        &[(
            "big.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1,1e300\n"),
        )],
        "simulate --scenario profile --profile big.csv",
        &["line 3", "command 1e300 mm is beyond ±10000 mm"],
    ),
    with_files(
        "command of 20 m",
        &[(
            "far.csv",
            Text("time_s,rod_position_command_mm\n0,0\n1,-20000\n"),
        )],
        "simulate --scenario profile --profile far.csv",
        &["line 3", "command -20000 mm"],
    ),
    case(
        "Bode at 1e300 Hz",
        "bode --input position_command --output rod_position --frequencies 1e300",
        &["invalid frequency 1e300 Hz", "from 0 to 1e12 Hz"],
    ),
    case(
        "Bode up to 1e300 Hz",
        "bode --input position_command --output rod_position --f-max 1e300",
        &["[0.1 Hz, 1e300 Hz]", "f_max ≤ 1e12 Hz"],
    ),
    // ---- steps that cannot give a result ------------------------------------------------------
    case(
        "fixed step of 3 s",
        "simulate --scenario step --method rk4 --fixed-step 3",
        &["`--fixed-step` = 3 s", "RK4 is unstable beyond it"],
    ),
    case(
        "fixed step just beyond RK4's limit",
        "simulate --scenario step --method rk4 --fixed-step 4e-4",
        &["`--fixed-step` = 0.0004 s", "RK4 is unstable beyond it"],
    ),
    case(
        "largest step below round-off",
        "simulate --scenario step --max-step 1e-300",
        &["`--max-step` = 1e-300 s", "round-off"],
    ),
    case(
        "largest step beyond the budget",
        "simulate --scenario step --max-step 1e-9",
        &[
            "step budget of 50000000 steps exceeded at t = 0 s (last step 1e-9 s)",
            "raise the budget with --max-steps",
        ],
    ),
    case(
        "largest step beyond a small budget",
        "simulate --scenario profile --max-step 1e-3 --max-steps 1000",
        &["step budget of 1000 steps exceeded at t = 0 s (last step 0.001 s)"],
    ),
    // ---- cross-field rules across several --set ----------------------------------------------
    case(
        "two settings invalid together",
        "params --set prsm.load_friction_c=0.01 --set prsm.load_friction_d=0.05",
        &["prsm.load_friction_d", "|d| <= c = 0.01"],
    ),
    with_files(
        "file and setting invalid together",
        &[("c.toml", Text("[prsm]\nload_friction_d = 0.05\n"))],
        "params --config c.toml --set prsm.load_friction_c=0.04",
        &[
            "parameter file c.toml, line 2, column 1",
            "prsm.load_friction_d",
        ],
    ),
    case(
        "linear range that overflows",
        "sweep --param prsm.clearance --values lin:-1e308:1e308:5 --scenario step",
        &["lin:-1e308:1e308:5", "overflows"],
    ),
    case(
        "reversed linear range that overflows",
        "sweep --param structure.nut_mass --values lin:1.7e308:-1.7e308:3 --scenario modes",
        &["overflows"],
    ),
    // ---- paths with control characters are escaped ---------------------------------------------
    case(
        "escape sequence in the output path",
        "simulate --scenario step --out no\u{1b}[31m/out.csv",
        &["no\\u{1b}[31m/out.csv: directory no\\u{1b}[31m does not exist"],
    ),
    case(
        "newline in the output path",
        "simulate --scenario step --out a\nb/out.csv",
        &["a\\nb/out.csv: directory a\\nb does not exist"],
    ),
    with_files(
        "newline in the report directory",
        &[("plain.txt", Text("not a directory"))],
        "report --out-dir plain.txt/a\nb --quiet",
        &[
            "plain.txt exists and is not a directory",
            "under plain.txt/a\\nb",
        ],
    ),
    case(
        "newline in the parameter file name",
        "params --config a\nb.toml",
        &["parameter file a\\nb.toml"],
    ),
    // ---- results of an unstable loop ------------------------------------------------------------
    case(
        "margins of an unstable loop",
        "margins --set controller.position_gain=1e8",
        &[
            "the closed position loop is unstable: 2 poles with Re λ > 0",
            "margins are not meaningful",
        ],
    ),
    // ---- model files ------------------------------------------------------------------------
    with_files(
        "model file: unknown part type",
        &[(
            "m.toml",
            Text("[[part]]\nname = \"\"\ntype = \"drive_chian\"\n"),
        )],
        "modes --model m.toml",
        &[
            "model file m.toml, line 3, column 1",
            "`part[1].type`",
            "did you mean `drive_chain`",
        ],
    ),
    with_files(
        "model file: unknown key of a part",
        &[(
            "m.toml",
            Text("[[part]]\nname = \"\"\ntype = \"drive_chain\"\nknid = \"direct\"\n"),
        )],
        "modes --model m.toml",
        &["line 4", "`part[1].knid`", "did you mean `kind`"],
    ),
    with_files(
        "model file: a connection to a node that does not exist",
        &[(
            "m.toml",
            Text("[[part]]\nname = \"left\"\ntype = \"drive_chain\"\nsurface = \"surfce\"\n"),
        )],
        "modes --model m.toml",
        &["line 4", "`part[1].surface`", "a node of the model: ground"],
    ),
    with_files(
        "model file: a node declared after its use",
        &[(
            "m.toml",
            Text(
                "[[part]]\nname = \"left\"\ntype = \"drive_chain\"\nsurface = \"flap\"\n\n\
                 [[part]]\nname = \"flap\"\ntype = \"mass\"\nmass = 20.0\n",
            ),
        )],
        "modes --model m.toml",
        &["`part[1].surface`", "`flap` is declared further down"],
    ),
    with_files(
        "model file: two parts under one name",
        &[(
            "m.toml",
            Text(
                "[[part]]\nname = \"flap\"\ntype = \"mass\"\nmass = 20.0\n\n\
                 [[part]]\nname = \"flap\"\ntype = \"mass\"\nmass = 20.0\n",
            ),
        )],
        "modes --model m.toml",
        &["`part[2].name`", "declares `flap` already"],
    ),
    with_files(
        "model file: a mass out of range",
        &[(
            "m.toml",
            Text("[[part]]\nname = \"flap\"\ntype = \"mass\"\nmass = -2.0\n"),
        )],
        "modes --model m.toml",
        &["line 4", "`flap.mass` = -2 is out of range"],
    ),
    with_files(
        "model file: a chain's parameter out of range",
        &[(
            "m.toml",
            Text(
                "[sets.left.prsm]\nclearance = -1.0\n\n[[part]]\nname = \"left\"\n\
                 type = \"drive_chain\"\n",
            ),
        )],
        "modes --model m.toml",
        &["line 2", "`left.prsm.clearance` = -1 is out of range"],
    ),
    case(
        "model file that does not exist",
        "modes --model missing.toml",
        &["model file missing.toml"],
    ),
    with_files(
        "a key of no set of the model",
        &[(
            "m.toml",
            Text("[[part]]\nname = \"left\"\ntype = \"drive_chain\"\n"),
        )],
        "simulate --scenario step --model m.toml --set middle.prsm.clearance=1e-5",
        &["middle.prsm.clearance"],
    ),
    with_files(
        "margins of a model of two chains without --loop",
        &[(
            "m.toml",
            Text(
                "[[part]]\nname = \"flap\"\ntype = \"mass\"\nmass = 20.0\n\n\
                 [[part]]\nname = \"left\"\ntype = \"drive_chain\"\nsurface = \"flap\"\n\n\
                 [[part]]\nname = \"right\"\ntype = \"drive_chain\"\nsurface = \"flap\"\n",
            ),
        )],
        "margins --model m.toml",
        &["`--loop` = none", "the model has left, right"],
    ),
    with_files(
        "margins of a chain the model does not have",
        &[(
            "m.toml",
            Text(
                "[[part]]\nname = \"flap\"\ntype = \"mass\"\nmass = 20.0\n\n\
                 [[part]]\nname = \"left\"\ntype = \"drive_chain\"\nsurface = \"flap\"\n\n\
                 [[part]]\nname = \"right\"\ntype = \"drive_chain\"\nsurface = \"flap\"\n",
            ),
        )],
        "margins --model m.toml --loop rigth",
        &[
            "`--loop` = rigth",
            "a chain of the model: left, right (did you mean `right`?)",
        ],
    ),
    with_files(
        "model file: two motors in one chain of blocks",
        &[(
            "m.toml",
            Text(
                "[[part]]\nname = \"\"\ntype = \"chain\"\n\n[[part]]\nname = \"m1\"\n\
                 type = \"motor\"\nchain = \"\"\n\n[[part]]\nname = \"m2\"\ntype = \"motor\"\n\
                 chain = \"\"\n",
            ),
        )],
        "modes --model m.toml",
        &[
            "line 13",
            "`part[3].chain`",
            "line 5 declares the motor `m1`",
        ],
    ),
    with_files(
        "model file: a chain of blocks missing a block",
        &[(
            "m.toml",
            Text(
                "[[part]]\nname = \"left\"\ntype = \"chain\"\n\n[[part]]\nname = \"m\"\n\
                 type = \"motor\"\nchain = \"left\"\n\n[[part]]\nname = \"c\"\n\
                 type = \"controller\"\nchain = \"left\"\n",
            ),
        )],
        "modes --model m.toml",
        &["line 2", "`part[1].name`", "`left` has no screw_drive"],
    ),
    // ---- argument syntax (clap: exit code 2, usage hint after the first line) ----------------
    Case {
        code: 2,
        ..case(
            "missing required option",
            "simulate",
            &["the following required arguments were not provided"],
        )
    },
    Case {
        code: 2,
        ..case(
            "unknown option",
            "simulate --scenario step --tolerance 1e-6",
            &["unexpected argument '--tolerance'"],
        )
    },
    Case {
        code: 2,
        ..case(
            "text for a count",
            "simulate --scenario step --max-steps many",
            &["invalid value 'many' for '--max-steps <MAX_STEPS>'"],
        )
    },
    // ---- the FMU's version -------------------------------------------------------------------
    with_files(
        "fmu of an FMI version it does not write",
        &[("lib.so", Text("library"))],
        "fmu --library lib.so --fmi-version 1 --out x.fmu",
        &["--fmi-version = 1: allowed 2 (FMI 2.0) or 3 (FMI 3.0)"],
    ),
];

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ema-robustness-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn ema_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ema"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn write_file(dir: &Path, name: &str, content: Content) {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    match content {
        Text(text) => std::fs::write(path, text).unwrap(),
        Bytes(bytes) => std::fs::write(path, bytes).unwrap(),
        ProfileRows(rows) => {
            let mut file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
            file.write_all(HEADER.as_bytes()).unwrap();
            for k in 0..rows {
                writeln!(file, "{}.{:03},0", k / 1000, k % 1000).unwrap();
            }
            file.flush().unwrap();
        }
        Link(target) => {
            let _ = std::fs::remove_file(&path);
            std::os::unix::fs::symlink(target, &path).unwrap();
        }
        Fifo => {
            let _ = std::fs::remove_file(&path);
            let status = Command::new("mkfifo").arg(&path).status().unwrap();
            assert!(status.success(), "mkfifo failed");
        }
    }
}

/// Replaces the number after each of `markers` by `…`.
fn mask_numbers(message: &str) -> String {
    let mut out = message.to_owned();
    for marker in ["at t = ", "(last step "] {
        if let Some(start) = out.find(marker).map(|p| p + marker.len()) {
            let end = out[start..]
                .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+')))
                .map_or(out.len(), |p| start + p);
            out.replace_range(start..end, "…");
        }
    }
    out
}

fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

fn describe_file(name: &str, content: Content) -> String {
    match content {
        Text("") => format!("`{name}`: (empty)"),
        Text(text) => {
            let shown: String = text.replace('\n', "⏎");
            format!("`{name}`: `{}`", cell(&shown))
        }
        Bytes(bytes) => {
            let shown = String::from_utf8_lossy(bytes).replace('\n', "⏎");
            format!("`{name}`: `{}` (invalid UTF-8)", cell(&shown))
        }
        ProfileRows(rows) => format!("`{name}`: header + {rows} valid rows"),
        Link(target) => format!("`{name}`: a symbolic link to `{target}`"),
        Fifo => format!("`{name}`: a FIFO (named pipe)"),
    }
}

fn quote_arg(arg: &str) -> String {
    if arg.contains(char::is_control) {
        // As a shell would take it, with the control characters spelt out.
        let escaped: String = arg
            .chars()
            .map(|c| match c {
                '\n' => "\\n".to_owned(),
                '\u{1b}' => "\\e".to_owned(),
                c if c.is_control() => format!("\\x{:02x}", c as u32),
                c => c.to_string(),
            })
            .collect();
        format!("$'{escaped}'")
    } else if arg.is_empty() || arg.contains([' ', '[', ']', '*', '\'']) {
        format!("'{arg}'")
    } else {
        arg.to_owned()
    }
}

const TABLE_BEGIN: &str = "<!-- BEGIN GENERATED CASES (crates/ema-cli/tests/robustness.rs) -->";
const TABLE_END: &str = "<!-- END GENERATED CASES -->";

#[test]
fn bad_inputs_are_refused_with_one_line_each() {
    assert!(CASES.len() >= 40);
    let dir = scratch("cases");
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for (number, case) in CASES.iter().enumerate() {
        for (name, content) in case.files {
            write_file(&dir, name, *content);
        }
        let args: Vec<&str> = case.command.split(' ').collect();
        let out = ema_in(&dir, &args);
        let code = out.status.code().unwrap_or(-1);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let first = stderr.lines().next().unwrap_or("").to_owned();
        let mut problems = Vec::new();
        if code != case.code {
            problems.push(format!("exit code {code}, expected {}", case.code));
        }
        if !out.stdout.is_empty() {
            problems.push(format!(
                "stdout not empty: {}",
                String::from_utf8_lossy(&out.stdout)
            ));
        }
        if !first.starts_with("error: ") {
            problems.push("stderr does not start with `error: `".to_owned());
        }
        if case.code == 1 && stderr.trim_end().lines().count() != 1 {
            problems.push("stderr is not one line".to_owned());
        }
        // No refusal touches an input: every file the case made is as it was.
        for (name, content) in case.files {
            if let Text(text) = content
                && std::fs::read_to_string(dir.join(name)).ok().as_deref() != Some(*text)
            {
                problems.push(format!("{name} was changed"));
            }
        }
        for expected in case.expect {
            if !first.contains(expected) {
                problems.push(format!("message lacks `{expected}`"));
            }
        }
        if !problems.is_empty() {
            failures.push(format!(
                "case {} ({}), `ema {}`: {}\n  stderr: {stderr}",
                number + 1,
                case.what,
                case.command,
                problems.join("; ")
            ));
        }
        let message = first.trim_start_matches("error: ");
        let message = if case.volatile {
            mask_numbers(message)
        } else {
            message.to_owned()
        };
        let mut input = case.what.to_owned();
        for (name, content) in case.files {
            input.push_str("; ");
            input.push_str(&describe_file(name, *content));
        }
        let command: Vec<String> = args.iter().map(|a| quote_arg(a)).collect();
        rows.push(format!(
            "| {} | {} | `ema {}` | {} | {} |",
            number + 1,
            cell(&input),
            cell(&command.join(" ")),
            code,
            cell(&message)
        ));
    }
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));

    let table = format!(
        "| # | bad input | command | exit | message (the one line on stderr, after `error: `) \
         |\n|---|---|---|---|---|\n{}",
        rows.join("\n")
    );
    sync_generated_table(TABLE_BEGIN, TABLE_END, &table);
}

/// Writes `table` between the markers `begin` and `end` of docs/robustness.md with
/// `EMA_WRITE_DOCS=1`; otherwise asserts that it stands there already, so that the document
/// states what the tests measured.
fn sync_generated_table(begin: &str, end: &str, table: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/robustness.md");
    let document = std::fs::read_to_string(&path).unwrap_or_default();
    let (Some(from), Some(to)) = (document.find(begin), document.find(end)) else {
        panic!(
            "{} has no generated-table markers `{begin}` … `{end}`",
            path.display()
        );
    };
    let current = &document[from..to + end.len()];
    let generated = format!("{begin}\n{table}\n{end}");
    if std::env::var("EMA_WRITE_DOCS").as_deref() == Ok("1") {
        let updated = document.replacen(current, &generated, 1);
        std::fs::write(&path, updated).unwrap();
    } else {
        assert!(
            current == generated,
            "docs/robustness.md is stale between `{begin}` and `{end}`: rerun with \
             EMA_WRITE_DOCS=1 (cargo test -p ema-cli --test robustness)"
        );
    }
}

#[test]
fn verbose_adds_the_chain_of_causes() {
    let dir = scratch("verbose");
    std::fs::write(dir.join("p.toml"), "[prsm]\nclearance = -1\n").unwrap();
    let out = ema_in(&dir, &["--verbose", "params", "--config", "p.toml"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(out.status.code(), Some(1));
    assert!(lines.len() >= 2, "{stderr}");
    assert!(lines[0].starts_with("error: parameter file p.toml, line 2"));
    assert!(lines[1].starts_with("  caused by: parameter `prsm.clearance`"));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".tmp"))
        .collect()
}

#[test]
fn a_run_that_fails_mid_way_leaves_the_old_file_untouched_and_no_temporary() {
    let dir = scratch("failed-run");
    std::fs::write(dir.join("out.csv"), PREVIOUS_RESULT).unwrap();
    // The budget runs out at t ≈ 0.5 s, after thousands of rows have been written.
    let out = ema_in(
        &dir,
        &[
            "simulate",
            "--scenario",
            "step",
            "--max-steps",
            "3000",
            "--out",
            "out.csv",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("step budget of 3000 steps"));
    assert_previous_result_kept(&dir);
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));

    // A successful run replaces it with a whole file.
    let out = ema_in(
        &dir,
        &["simulate", "--scenario", "step", "--out", "out.csv"],
    );
    assert_eq!(out.status.code(), Some(0));
    let text = std::fs::read_to_string(dir.join("out.csv")).unwrap();
    assert_eq!(text.lines().count(), 20_002);
    assert!(text.lines().nth(20_001).unwrap().starts_with("2.000000,"));
    assert!(temporaries(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// What `out.csv` holds before a run that must leave it alone.
const PREVIOUS_RESULT: &str = "the previous result\n";

/// Asserts that `out.csv` in `dir` still holds [`PREVIOUS_RESULT`].
fn assert_previous_result_kept(dir: &Path) {
    assert_eq!(
        std::fs::read_to_string(dir.join("out.csv")).unwrap(),
        PREVIOUS_RESULT
    );
}

/// Starts about four seconds of work writing `out.csv` over [`PREVIOUS_RESULT`] in `dir`, and
/// returns once it is writing (its temporary file exists) and has been for 200 ms, so that a
/// signal sent then lands mid-write.
fn start_a_long_run(dir: &Path) -> std::process::Child {
    std::fs::write(dir.join("out.csv"), PREVIOUS_RESULT).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args("simulate --scenario profile --method rk4 --fixed-step 1e-5 --out out.csv".split(' '))
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while temporaries(dir).is_empty() && started.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert_eq!(temporaries(dir).len(), 1, "the run never started writing");
    std::thread::sleep(std::time::Duration::from_millis(200));
    child
}

#[test]
fn a_killed_run_never_touches_the_destination() {
    let dir = scratch("killed-run");
    let mut child = start_a_long_run(&dir);
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert_previous_result_kept(&dir);
    // SIGKILL cannot be caught: its half-written temporary file may stay behind, under a
    // hidden name that no reader takes for the result.
    for name in temporaries(&dir) {
        assert!(
            name.starts_with(".out.csv.") && name.ends_with(".tmp"),
            "{name}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn metrics_json(dir: &Path, args: &[&str]) -> serde_json::Map<String, serde_json::Value> {
    let out = ema_in(dir, args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    value.as_object().unwrap().clone()
}

/// Relative agreement required between the default and the fixed-step solutions: 0.1 %, the
/// accuracy rule of the default method (every metric within 0.1 % of its converged value;
/// tightening the tolerances tenfold moves none by more than 0.1 %,
/// `crates/ema-system/tests/convergence.rs`). RK4 at 1e-4 s has a global error of order h⁴,
/// far below that, so a larger gap would mean that one of the solvers is wrong, not merely
/// less accurate. The observed gaps are in docs/robustness.md.
const CROSS_CHECK_TOLERANCE: f64 = 1e-3;

#[test]
fn adaptive_and_fixed_step_solvers_agree_on_every_metric() {
    let dir = scratch("cross-check");
    let mut rows = Vec::new();
    for (scenario, metrics) in [
        (
            "step",
            &[
                "overshoot_percent",
                "residual_p2p_m",
                "rise_time_s",
                "settling_time_s",
            ][..],
        ),
        (
            "profile",
            &[
                "max_error_m",
                "relative_error",
                "rms_error_m",
                "peak_current_a",
                "peak_speed_rad_s",
            ][..],
        ),
    ] {
        let adaptive = metrics_json(&dir, &["simulate", "--scenario", scenario, "--json"]);
        let fixed = metrics_json(
            &dir,
            &[
                "simulate",
                "--scenario",
                scenario,
                "--json",
                "--method",
                "rk4",
                "--fixed-step",
                "1e-4",
            ],
        );
        for name in metrics {
            match (adaptive[*name].as_f64(), fixed[*name].as_f64()) {
                (Some(a), Some(f)) => {
                    let gap = (a - f).abs() / a.abs().max(f.abs());
                    eprintln!("{scenario} {name}: adaptive {a:.9e}, rk4 {f:.9e}, gap {gap:.2e}");
                    assert!(
                        gap <= CROSS_CHECK_TOLERANCE,
                        "{scenario} {name}: {a} vs {f}"
                    );
                    rows.push(format!(
                        "| {scenario} {} | {} | {} | {gap:.1e} |",
                        label(name),
                        with_unit(name, a),
                        with_unit(name, f)
                    ));
                }
                // A metric not reached (null) must be unreached by both.
                (a, f) => {
                    assert_eq!(a, f, "{scenario} {name}");
                    rows.push(format!(
                        "| {scenario} {} | not reached | not reached | (both) |",
                        label(name)
                    ));
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    let table = format!(
        "| metric | default method | rk4, h = 1e-4 s | relative gap |\n|---|---|---|---|\n{}",
        rows.join("\n")
    );
    sync_generated_table(AGREEMENT_BEGIN, AGREEMENT_END, &table);
}

const AGREEMENT_BEGIN: &str =
    "<!-- BEGIN GENERATED AGREEMENT (crates/ema-cli/tests/robustness.rs) -->";
const AGREEMENT_END: &str = "<!-- END GENERATED AGREEMENT -->";
const EXTREME_BEGIN: &str =
    "<!-- BEGIN GENERATED EXTREMES (crates/ema-cli/tests/robustness.rs) -->";
const EXTREME_END: &str = "<!-- END GENERATED EXTREMES -->";

/// A metric's `--json` key without its unit suffix, in words.
fn label(name: &str) -> String {
    let bare = ["_percent", "_rad_s", "_m", "_s", "_a"]
        .iter()
        .find_map(|suffix| name.strip_suffix(suffix))
        .unwrap_or(name);
    bare.replace('_', " ").replace("rms", "RMS")
}

/// A metric of the `--json` output, by its key's unit suffix, with seven significant digits
/// in the unit a reader expects.
fn with_unit(name: &str, value: f64) -> String {
    let (scaled, unit) = if name.ends_with("_percent") {
        (value, "%")
    } else if name == "relative_error" {
        (100.0 * value, "%")
    } else if name.ends_with("_s") && !name.ends_with("_rad_s") {
        (1e3 * value, "ms")
    } else if name.ends_with("_m") {
        if name.starts_with("residual") {
            (1e6 * value, "µm")
        } else {
            (1e3 * value, "mm")
        }
    } else if name.ends_with("_a") {
        (value, "A")
    } else if name.ends_with("_rad_s") {
        (value, "rad/s")
    } else {
        (value, "")
    };
    let digits = 6 - (scaled.abs().log10().floor() as i32).clamp(-6, 6);
    format!("{scaled:.*} {unit}", digits.max(0) as usize)
}

#[test]
fn the_same_input_gives_the_same_bytes() {
    let dir = scratch("determinism");
    let args = |out: &'static str| {
        [
            "simulate",
            "--scenario",
            "step",
            "--set",
            "prsm.clearance=1e-5",
            "--json",
            "--out",
            out,
        ]
    };
    let mut first = metrics_json(&dir, &args("a.csv"));
    let mut second = metrics_json(&dir, &args("b.csv"));
    assert_eq!(
        std::fs::read(dir.join("a.csv")).unwrap(),
        std::fs::read(dir.join("b.csv")).unwrap()
    );
    assert!(first.remove("wall_time_s").is_some());
    assert!(second.remove("wall_time_s").is_some());
    assert_eq!(first, second);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Step scenario with the small budgets of a test: either a result with finite metrics, or a
/// solver error that names the limit.
fn solve_or_name_the_limit(
    setting: &[(&str, f64)],
    max_steps: usize,
) -> Result<(f64, usize), String> {
    let mut parameters = EmaParameters::default();
    for (key, value) in setting {
        parameters.set_number(key, *value).unwrap();
    }
    let options = SimulationOptions {
        max_steps,
        wall_clock_limit_s: Some(20.0),
        ..SimulationOptions::default()
    };
    match run_scenario(&parameters, Scenario::Step, None, &options, &mut NoTrace) {
        Ok(report) => {
            let Metrics::Step(m) = report.metrics else {
                panic!("step metrics expected")
            };
            assert!(m.overshoot_percent.is_finite() && m.residual_p2p_m.is_finite());
            let s = report.statistics;
            Ok((m.overshoot_percent, s.accepted_steps + s.rejected_steps))
        }
        Err(error) => {
            let text = error.to_string();
            match error {
                EmaError::Solver(
                    SolverError::StepBudgetExceeded { .. }
                    | SolverError::WallClockExceeded { .. }
                    | SolverError::StepSizeUnderflow { .. }
                    | SolverError::NonFiniteState { .. },
                ) => Err(text),
                other => panic!("{setting:?}: not a solver limit: {other}"),
            }
        }
    }
}

#[test]
fn extreme_parameters_solve_or_fail_with_the_limit_named() {
    let cases: Vec<Vec<(&str, f64)>> = vec![
        vec![("prsm.contact_stiffness", 1e4)],
        vec![("prsm.contact_stiffness", 1e12)],
        vec![("structure.nut_rod_stiffness", 1e4)],
        vec![("structure.nut_rod_stiffness", 1e12)],
        vec![("structure.anchorage_stiffness", 1e4)],
        vec![("structure.anchorage_stiffness", 1e12)],
        vec![("structure.transmission_stiffness", 1e4)],
        vec![("structure.transmission_stiffness", 1e12)],
        vec![("prsm.clearance", 1e-3)],
        vec![("structure.nut_mass", 1e-3)],
        vec![("structure.rod_mass", 1e-3)],
        vec![("structure.housing_mass", 1e-3)],
        // J = 1e-5 kg·m² on the 0.1 m arm: a 1 g surface.
        vec![("structure.surface_inertia", 1e-5)],
        vec![
            ("structure.nut_mass", 1e-3),
            ("prsm.contact_stiffness", 1e12),
        ],
    ];
    // Two threads (the machine's two cores), each case with a 100 000-step budget.
    let run = |part: &[Vec<(&str, f64)>]| {
        part.iter()
            .map(|c| (format!("{c:?}"), solve_or_name_the_limit(c, 100_000)))
            .collect::<Vec<_>>()
    };
    let (left, right) = cases.split_at(cases.len() / 2);
    // Per case: its description and the overshoot and step count, or the limit it hit.
    type Outcome = (String, Result<(f64, usize), String>);
    let results: Vec<Outcome> = std::thread::scope(|scope| {
        let a = scope.spawn(|| run(left));
        let b = scope.spawn(|| run(right));
        let mut all = a.join().unwrap();
        all.extend(b.join().unwrap());
        all
    });
    let mut rows = Vec::new();
    for ((case, result), setting) in results.iter().zip(&cases) {
        eprintln!("{case}: {result:?}");
        let keys: Vec<String> = setting
            .iter()
            .map(|(k, v)| format!("`{k} = {v:e}`"))
            .collect();
        match result {
            Ok((overshoot, steps)) => rows.push(format!(
                "| {} | {steps} | {overshoot:.2} % |",
                keys.join(" and ")
            )),
            Err(message) => {
                assert!(
                    message.contains("step budget of 100000 steps"),
                    "{case}: {message}"
                );
                rows.push(format!(
                    "| {} | over the 100 000-step test budget | – |",
                    keys.join(" and ")
                ));
            }
        }
    }
    sync_generated_table(
        EXTREME_BEGIN,
        EXTREME_END,
        &format!(
            "| step scenario with (default method) | steps (accepted + rejected) | overshoot \
             |\n|---|---|---|\n{}",
            rows.join("\n")
        ),
    );
    // The soft ones and the wide clearance solve within the budget.
    assert!(results.iter().filter(|(_, r)| r.is_ok()).count() >= 5);
    // And a stiff one solves when given the budget it needs (about 0.9 million steps, accepted + rejected).
    assert!(solve_or_name_the_limit(&[("prsm.contact_stiffness", 1e12)], 2_000_000).is_ok());
}

#[test]
fn a_wall_clock_budget_stops_a_run_that_would_take_long() {
    let mut parameters = EmaParameters::default();
    parameters.set_number("structure.nut_mass", 1e-3).unwrap();
    parameters
        .set_number("prsm.contact_stiffness", 1e12)
        .unwrap();
    // The explicit method needs some 22 million steps here (the stiff default takes a few
    // thousand, well within the budget): it is the run that would take long.
    let options = SimulationOptions {
        wall_clock_limit_s: Some(0.2),
        ..SimulationOptions::dormand_prince()
    };
    let started = std::time::Instant::now();
    let error =
        run_scenario(&parameters, Scenario::Step, None, &options, &mut NoTrace).unwrap_err();
    assert!(started.elapsed().as_secs_f64() < 5.0);
    assert!(
        matches!(
            error,
            EmaError::Solver(SolverError::WallClockExceeded { limit_s, .. }) if limit_s == 0.2
        ),
        "{error}"
    );
    // The fixed-step method refuses at once a step count over its budget.
    let options = SimulationOptions {
        method: Method::FixedStep(1e-8),
        ..SimulationOptions::default()
    };
    let started = std::time::Instant::now();
    let error = run_scenario(
        &EmaParameters::default(),
        Scenario::Step,
        None,
        &options,
        &mut NoTrace,
    )
    .unwrap_err();
    assert!(started.elapsed().as_secs_f64() < 1.0);
    assert!(matches!(
        error,
        EmaError::Solver(SolverError::StepBudgetExceeded { time, .. }) if time == 0.0
    ));
}

#[test]
fn an_unwritable_stderr_or_stdout_is_an_exit_code_not_a_panic() {
    let dir = scratch("full");
    let full = || {
        std::process::Stdio::from(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap(),
        )
    };
    let run = |args: &[&str], stdout_full: bool| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_ema"));
        command.args(args).current_dir(&dir);
        if stdout_full {
            command.stdout(full());
        } else {
            command.stderr(full()).stdout(std::process::Stdio::null());
        }
        command.output().unwrap().status.code()
    };
    // A refusal (exit 1) and a usage error (exit 2) whose message cannot be written.
    assert_eq!(
        run(&["params", "--set", "prsm.clearance=-1"], false),
        Some(1)
    );
    assert_eq!(run(&["simulate", "--tolerance", "1"], false), Some(2));
    assert_eq!(
        run(&["--verbose", "params", "--config", "absent.toml"], false),
        Some(1)
    );
    // Output that cannot be written is a failure of the command, not a panic.
    assert_eq!(run(&["params"], true), Some(1));
    assert_eq!(run(&["margins"], true), Some(1));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_constant_command_has_an_undefined_relative_error_not_nan() {
    let dir = scratch("constant");
    std::fs::write(
        dir.join("flat.csv"),
        "time_s,rod_position_command_mm\n0,0.5\n0.2,0.5\n",
    )
    .unwrap();
    let args = ["simulate", "--scenario", "profile", "--profile", "flat.csv"];
    let json = metrics_json(&dir, &[&args[..], &["--json"]].concat());
    assert!(json["relative_error"].is_null(), "{json:?}");
    let reason = json["relative_error_undefined"].as_str().unwrap();
    assert!(reason.contains("constant"), "{reason}");
    assert!(json["max_error_m"].as_f64().unwrap().is_finite());
    let out = ema_in(&dir, &args);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("relative error       undefined: the command is constant"));
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn two_settings_valid_only_together_are_accepted_in_either_order() {
    let dir = scratch("together");
    for settings in [
        ["prsm.load_friction_c=0.01", "prsm.load_friction_d=0.005"],
        ["prsm.load_friction_d=0.005", "prsm.load_friction_c=0.01"],
    ] {
        let out = ema_in(
            &dir,
            &["params", "--set", settings[0], "--set", settings[1]],
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("load_friction_c = 0.01"), "{text}");
        assert!(text.contains("load_friction_d = 0.005"), "{text}");
    }
    // A file whose value only a later --set makes valid.
    std::fs::write(dir.join("d.toml"), "[prsm]\nload_friction_d = 0.1\n").unwrap();
    let out = ema_in(
        &dir,
        &[
            "params",
            "--config",
            "d.toml",
            "--set",
            "prsm.load_friction_c=0.2",
        ],
    );
    assert_eq!(out.status.code(), Some(0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_signal_removes_the_temporary_file_and_exits_with_the_conventional_code() {
    for (signal, code) in [("TERM", 143), ("INT", 130), ("HUP", 129)] {
        let dir = scratch(&format!("signal-{signal}"));
        let child = start_a_long_run(&dir);
        let sent = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let output = child.wait_with_output().unwrap();
        assert_eq!(output.status.code(), Some(code), "SIG{signal}");
        // It says why it stopped and what it did not write, on one line.
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.starts_with(&format!("error: stopped by SIG{signal}"))
                && stderr.contains("out.csv not written"),
            "{stderr}"
        );
        assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
        assert_previous_result_kept(&dir);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn links_are_kept_and_long_names_work() {
    let dir = scratch("links");
    // A dangling link is refused: nothing is created through it.
    std::os::unix::fs::symlink("target.csv", dir.join("link.csv")).unwrap();
    let args = ["simulate", "--scenario", "step", "--out", "link.csv"];
    let out = ema_in(&dir, &args);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dangling link"));
    assert!(!dir.join("target.csv").exists());
    // A link to a file: its target is replaced, the link stays a link.
    std::fs::write(dir.join("target.csv"), "old").unwrap();
    let out = ema_in(&dir, &args);
    assert_eq!(out.status.code(), Some(0));
    let link = std::fs::symlink_metadata(dir.join("link.csv")).unwrap();
    assert!(link.file_type().is_symlink());
    let text = std::fs::read_to_string(dir.join("target.csv")).unwrap();
    assert!(text.starts_with("time,"));
    // A 254-byte name: its temporary name must not exceed the 255-byte limit.
    let name = format!("{}.csv", "n".repeat(250));
    let out = ema_in(&dir, &["simulate", "--scenario", "step", "--out", &name]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join(&name).is_file());
    assert!(temporaries(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn modes_say_when_the_loop_is_unstable() {
    let dir = scratch("unstable-modes");
    let args = ["modes", "--set", "controller.position_gain=1e8"];
    let out = ema_in(&dir, &args);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    let statement = text
        .lines()
        .find(|l| l.starts_with("the closed loop is UNSTABLE: 2 poles with Re λ > 0"))
        .unwrap_or_else(|| panic!("no instability statement in:\n{text}"));
    assert!(statement.contains("grow without bound"), "{statement}");
    let json = metrics_json(&dir, &[&args[..], &["--json"]].concat());
    assert_eq!(json["closed_loop_stable"], serde_json::Value::Bool(false));
    assert_eq!(json["structural_stable"], serde_json::Value::Bool(true));
    let poles = json["unstable_poles"]["closed_loop"].as_array().unwrap();
    assert_eq!(poles.len(), 1);
    assert!(poles[0]["re"].as_f64().unwrap() > 0.0);
    // The defaults are stable, and say nothing of the kind.
    let out = ema_in(&dir, &["modes"]);
    assert!(!String::from_utf8_lossy(&out.stdout).contains("UNSTABLE"));
    let json = metrics_json(&dir, &["modes", "--json"]);
    assert_eq!(json["closed_loop_stable"], serde_json::Value::Bool(true));
    // Absurd but accepted parameters: no number is printed with more than a dozen digits.
    let out = ema_in(&dir, &["modes", "--set", "prsm.contact_stiffness=1e300"]);
    let text = String::from_utf8_lossy(&out.stdout);
    let longest = text
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest <= 12, "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn runs_that_succeed_say_what_their_figures_are() {
    let dir = scratch("truthful");
    // `thermal.enabled = true` in the parameters is a mission run, as `--thermal` is, not a
    // plain run that diverges blaming the parameters.
    let out = ema_in(
        &dir,
        &[
            "simulate",
            "--scenario",
            "step",
            "--set",
            "thermal.enabled=true",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("mission run") && stdout.contains("peak winding temperature"));
    assert!(
        !stdout.contains("NaN") && !stdout.contains("inf "),
        "{stdout}"
    );
    // A Monte Carlo metric that is undefined in every sample (a rise never reached) is
    // neither a figure nor a bare `-`: the table says so, and a note counts what was left out.
    std::fs::write(
        dir.join("slow.toml"),
        "[\"controller.current_limit\"]\ndistribution = \"uniform\"\nlower = 0.01\nupper = 0.02\n",
    )
    .unwrap();
    let out = ema_in(
        &dir,
        &[
            "montecarlo",
            "--tolerances",
            "slow.toml",
            "--samples",
            "2",
            "--scenario",
            "step",
            "--quiet",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0));
    let rise = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("rise_time_s"))
        .unwrap();
    assert!(
        rise.contains("no finite") && !rise.contains(" - "),
        "{rise}"
    );
    assert!(
        stdout.contains("note: rise_time_s: 2 value(s) not finite (NaN or ±inf"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
