//! Data files read by railbridge: every bad value refused with the file, the key, what was expected and
//! what came; sizes derived from files bounded before anything is allocated; profile points checked;
//! file values within the bounds the units declare; a unit reading only its own resources; and a
//! property test running the `railbridge` binary on mutated shipped files (exit status 0 or 1, with a
//! message naming the file, never a panic or a signal).

use railbridge::fmus::train::{description, TrainUnit, TrainUnitParams};
use railbridge::profile::{FileConvention, WheelProfile};
use railbridge::structure::{BridgeDefinition, FeBridge, SolveOptions};
use railbridge::vehicle::definition::{TrainDefinition, MAX_CARS, MAX_FRICTION};
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn shipped(rel: &str) -> String {
    std::fs::read_to_string(repo().join("resources").join(rel)).unwrap()
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-input-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn train_err(text: &str) -> String {
    TrainDefinition::from_toml_str(text, Path::new("t_bad.toml")).unwrap_err().to_string()
}

fn bridge_err(text: &str) -> String {
    BridgeDefinition::from_toml_str(text, "b_bad.toml").unwrap_err().to_string()
}

/// Item 12.2: `count = 1e12` aborted the process allocating the cars; now refused on the count as
/// written, with the file, the key and the limit.
#[test]
fn huge_car_count_is_refused_before_allocating() {
    let text = shipped("trains/shinkansen.toml").replacen("count = 1\n", "count = 1000000000000\n", 1);
    assert!(text.contains("count = 1000000000000"));
    let m = train_err(&text);
    assert!(m.contains("t_bad.toml") && m.contains("car[1].count") && m.contains(&format!("at most {MAX_CARS}")) && m.contains("1000000000000"), "{m}");
    // Within the limit, the cars are expanded.
    let ok = TrainDefinition::from_toml_str(&text.replace("count = 1000000000000", "count = 7"), Path::new("t.toml")).unwrap();
    assert_eq!(ok.cars.len(), 7);
    // Moving-force axles alike.
    let mf = shipped("trains/moving_force.toml");
    let axles = mf.lines().find(|l| l.trim_start().starts_with("axles")).unwrap();
    let m = train_err(&mf.replace(axles, "axles = 1000000000000"));
    assert!(m.contains("moving_force.axles") && m.contains("at most"), "{m}");
}

/// Item 12.2: `element_length = 1e-7` (no track) and `sleeper_spacing = 1e-7` (track) aborted
/// allocating the model; now refused with the file, the key and the DOF limit.
#[test]
fn tiny_element_length_is_refused_before_allocating() {
    let span = shipped("bridges/simple_span.toml");
    let line = span.lines().find(|l| l.trim_start().starts_with("element_length")).unwrap();
    let m = bridge_err(&span.replace(line, "element_length = 1e-7"));
    assert!(m.contains("b_bad.toml") && m.contains("deck.element_length") && m.contains("at most 250000"), "{m}");
    let alverca = shipped("bridges/alverca.toml");
    let line = alverca.lines().find(|l| l.trim_start().starts_with("sleeper_spacing")).unwrap();
    let m = bridge_err(&alverca.replace(line, "sleeper_spacing = 1e-7"));
    assert!(m.contains("track.sleeper_spacing") && m.contains("degrees of freedom"), "{m}");
    let line = alverca.lines().find(|l| l.trim_start().starts_with("modes")).unwrap();
    let m = bridge_err(&alverca.replace(line, "modes = 1000000000"));
    assert!(m.contains("modes") && m.contains("at most 100"), "{m}");
}

/// The DOF estimate that guards the allocation bounds the models actually built from the shipped
/// files (6 per node), within 20 % above.
#[test]
fn dof_estimate_bounds_the_shipped_models() {
    for name in ["simple_span", "alverca", "volga"] {
        let def = BridgeDefinition::from_path(&repo().join(format!("resources/bridges/{name}.toml"))).unwrap();
        let est = def.dof_estimate();
        let b = FeBridge::new(&def, 1, SolveOptions::default()).unwrap();
        let dof = 6.0 * b.model().nodes.len() as f64;
        eprintln!("{name}: {dof} DOF, estimate {est}");
        assert!(est >= dof && est <= 1.2 * dof, "{name}: estimate {est} for {dof} DOF");
    }
}

/// Item 12.4: `friction = 5.0` was accepted while the train unit declares max 1; the file's bound is
/// the unit's.
#[test]
fn friction_beyond_the_unit_bound_is_refused() {
    let declared = description().variables.iter().find(|v| v.name == "friction").and_then(|v| v.max).unwrap();
    assert_eq!(declared, MAX_FRICTION, "the train unit's friction max and the train file's bound differ");
    let text = shipped("trains/shinkansen.toml");
    let text = if text.contains("friction =") { text } else { text.replacen("[contact]", "[contact]\nfriction = 0.3", 1) };
    let line = text.lines().find(|l| l.trim_start().starts_with("friction")).unwrap().to_string();
    let m = train_err(&text.replace(&line, "friction = 5.0"));
    assert!(m.contains("t_bad.toml") && m.contains("contact.friction") && m.contains("[0, 1]") && m.contains("found 5"), "{m}");
    assert!(TrainDefinition::from_toml_str(&text.replace(&line, "friction = 1.0"), Path::new("t.toml")).is_ok());
}

/// Item 12.5: an unknown `wheel_profile` named only key and value; now the file and the known names.
#[test]
fn unknown_wheel_profile_names_the_file_and_the_known_profiles() {
    let text = shipped("trains/shinkansen.toml");
    let text = if text.contains("wheel_profile") { text } else { text.replacen("[contact]", "[contact]\nwheel_profile = \"S1002\"", 1) };
    let line = text.lines().find(|l| l.trim_start().starts_with("wheel_profile")).unwrap().to_string();
    let m = train_err(&text.replace(&line, "wheel_profile = \"S1003\""));
    assert!(m.contains("t_bad.toml") && m.contains("contact.wheel_profile") && m.contains("one of S1002") && m.contains("S1003"), "{m}");
    let line2 = text.lines().find(|l| l.trim_start().starts_with("rail_profile"));
    if let Some(l) = line2 {
        let m = train_err(&text.replace(l, "rail_profile = \"60E2\""));
        assert!(m.contains("one of UIC60, 60E1"), "{m}");
    }
}

/// Item 11.6: one message form from the shared readers, in both files: file, dotted key, expected,
/// found; an undefined bearing type lists the defined ones.
#[test]
fn messages_name_file_dotted_key_expected_and_found() {
    let m = train_err(&shipped("trains/shinkansen.toml").replace("mass = 3040.0", "mass = -1.0"));
    assert!(m.contains("t_bad.toml") && m.contains("car[1].bogie.mass`: expected a value in [1, 1000000] kg, found -1"), "{m}");
    let alverca = shipped("bridges/alverca.toml");
    let line = alverca.lines().find(|l| l.trim_start().starts_with("bearing =")).unwrap();
    let m = bridge_err(&alverca.replacen(line, "bearing = \"teflon\"", 1));
    assert!(m.contains("b_bad.toml: supports[0].bearing: expected one of") && m.contains("monolithic") && m.contains("`teflon`"), "{m}");
    let line = alverca.lines().find(|l| l.contains("E = ") && !l.contains("pier")).unwrap();
    let bad = alverca.replacen(line, &line.replacen("E = ", "E = -", 1), 1);
    let m = bridge_err(&bad);
    assert!(m.contains("b_bad.toml") && m.contains(".E: expected a finite value > 0, found -"), "{m}");
}

fn s1002_table_with(line_no: usize, z: &str) -> String {
    let text = std::fs::read_to_string(repo().join("resources/contact/profiles/S1002_mbench.txt")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let fields: Vec<&str> = lines[line_no - 1].split_whitespace().collect();
    lines[line_no - 1] = format!("{} {z}", fields[0]);
    lines.join("\n") + "\n"
}

/// Item 12.3: one z of the S1002 table at 1e300 made `contact-geometry --wheel` panic ("capacity
/// overflow"); now the table is refused with the file, the line and the value, exit status 1.
#[test]
fn huge_profile_point_is_refused_with_file_and_line() {
    let dir = scratch("profile");
    let wheel = dir.join("S1002_huge.txt");
    std::fs::write(&wheel, s1002_table_with(200, "1e300")).unwrap();
    let e = WheelProfile::from_file(&wheel, FileConvention::Contact, 0.0).unwrap_err().to_string();
    assert!(e.contains("S1002_huge.txt") && e.contains("line 200") && e.contains("1e300") && e.contains("1000 mm"), "{e}");
    let out = Command::new(env!("CARGO_BIN_EXE_railbridge"))
        .args(["contact-geometry", "--wheel", wheel.to_str().unwrap(), "--out", dir.join("g.csv").to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("S1002_huge.txt") && stderr.contains("line 200"), "{stderr}");
    // A point of plausible size that makes the spline oscillate (a 0.9 m spike) is refused too,
    // instead of an unbounded contact-search grid.
    std::fs::write(&wheel, s1002_table_with(200, "900")).unwrap();
    let e = WheelProfile::from_file(&wheel, FileConvention::Contact, 0.0);
    assert!(e.is_err() || e.as_ref().is_ok_and(|w| w.profile.range().1 - w.profile.range().0 < 0.2), "{:?}", e.map(|w| w.profile.range()));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Item 11.8: a unit reads only its own `resources/`. A resources folder holding two of the shipped
/// train files but no aerodynamic table: a train name from it builds; a name that exists only in the
/// repository's resources (and the table `default.csv` the repository ships) is not found, although
/// the tests run with the repository as the current folder.
#[test]
fn a_unit_reads_only_its_own_resources() {
    let res = scratch("resources");
    std::fs::create_dir_all(res.join("trains")).unwrap();
    for f in ["sprung_mass.toml", "shinkansen.toml"] {
        std::fs::copy(repo().join("resources/trains").join(f), res.join("trains").join(f)).unwrap();
    }
    let params = |file: &str| TrainUnitParams { train_file: file.into(), ..TrainUnitParams::default() };
    let sprung = TrainUnit::build_model(Some(&res), TrainUnitParams { contact_model: "conical".into(), ..params("sprung_mass") });
    assert!(sprung.is_ok(), "{:?}", sprung.err().map(|e| e.to_string()));
    assert!(repo().join("resources/trains/shinkansen_2car.toml").is_file());
    let e = TrainUnit::build_model(Some(&res), params("shinkansen_2car")).err().unwrap().to_string();
    let looked = res.join("trains/shinkansen_2car.toml").display().to_string();
    assert!(e.contains("train file `shinkansen_2car` not found") && e.contains(&looked), "{e}");
    assert!(!e.contains(env!("CARGO_MANIFEST_DIR")), "{e}");
    assert!(repo().join("resources/aero/default.csv").is_file());
    let e = TrainUnit::build_model(Some(&res), params("shinkansen")).err().unwrap().to_string();
    assert!(e.contains("aerodynamic table `default.csv` not found") && e.contains(&res.join("aero/default.csv").display().to_string()), "{e}");
    // Without a resources folder a name is refused, saying why; a path is used as given.
    let e = TrainUnit::build_model(None, params("sprung_mass")).err().unwrap().to_string();
    assert!(e.contains("none was given"), "{e}");
    let path = res.join("trains/sprung_mass.toml");
    assert!(TrainUnit::build_model(None, TrainUnitParams { contact_model: "conical".into(), ..params(path.to_str().unwrap()) }).is_ok());
    // The bridge unit alike.
    let e = FeBridge::from_file("alverca", Some(&res), 1, SolveOptions::default()).err().unwrap().to_string();
    assert!(e.contains(&res.join("bridges/alverca.toml").display().to_string()), "{e}");
    std::fs::remove_dir_all(&res).unwrap();
}

/// SplitMix64: a fixed, dependency-free sequence for the mutants.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Byte ranges of the numbers in `text` (a digit, or a minus before one, not inside a word).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let in_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        if starts && !in_word {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"._eE+-".contains(&b[i])) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

const BAD_NUMBERS: [&str; 9] = ["1e300", "-1", "nan", "0", "1000000000000", "inf", "-1e300", "1e-300", "0.5"];

/// One mutant of `text`: a number replaced by a bad one (often), a line deleted or doubled, or the
/// text truncated.
fn mutate(text: &str, rng: &mut Rng) -> String {
    match rng.below(6) {
        0 => {
            let lines: Vec<&str> = text.lines().collect();
            let k = rng.below(lines.len());
            lines.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, l)| *l).collect::<Vec<_>>().join("\n")
        }
        1 => {
            let lines: Vec<&str> = text.lines().collect();
            let k = rng.below(lines.len());
            let mut out: Vec<&str> = lines.clone();
            out.insert(k, lines[k]);
            out.join("\n")
        }
        2 => {
            let mut cut = rng.below(text.len());
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
        _ => {
            let nums = numbers(text);
            let (s, e) = nums[rng.below(nums.len())];
            format!("{}{}{}", &text[..s], BAD_NUMBERS[rng.below(BAD_NUMBERS.len())], &text[e..])
        }
    }
}

/// Longest a mutant's run may take: every base run takes well under a second of simulated work, so a
/// run still going after this is one that a mutated size or time made unbounded.
const RUN_GUARD: std::time::Duration = std::time::Duration::from_secs(120);

/// Runs `railbridge ARGS` and checks the outcome: success (0), or exit status 1 with `file` named
/// on standard error (1); otherwise a description of the violation (a panic, a signal, a message
/// without the file, or a run not finished within [`RUN_GUARD`]).
fn check_run(args: &[&str], file: &Path) -> Result<usize, String> {
    let scratch = file.with_extension("stderr");
    let err = std::fs::File::create(&scratch).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_railbridge"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .stdout(std::process::Stdio::null())
        .stderr(err)
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if started.elapsed() > RUN_GUARD {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    let stderr = std::fs::read_to_string(&scratch).unwrap_or_default();
    let _ = std::fs::remove_file(&scratch);
    let name = file.file_name().unwrap().to_string_lossy();
    let Some(status) = status else {
        return Err(format!("{}: still running after {RUN_GUARD:?} (unbounded): {}", file.display(), stderr.trim()));
    };
    match status.code() {
        Some(0) => Ok(0),
        Some(1) if stderr.contains(&*name) => Ok(1),
        Some(1) => Err(format!("{}: exit 1 without naming the file: {}", file.display(), stderr.trim())),
        other => Err(format!("{}: exit status {other:?} (101 = panic, None = signal): {}", file.display(), stderr.trim())),
    }
}

/// The `railbridge` binary never panics or aborts on a mutated train, bridge or profile file: every
/// run ends with status 0 (the mutant is still valid) or 1 with a message naming the file. 40 mutants
/// per kind of file, from a fixed seed; a failing mutant is kept in the scratch folder.
#[test]
fn mutated_files_never_panic_and_name_the_file() {
    let dir = scratch("mutants");
    let mut rng = Rng(0x5eed_1234);
    let mut failures = Vec::new();
    let mut exits = [0usize; 2];
    let out = dir.join("out.csv");
    let out_s = out.to_str().unwrap().to_string();
    let sources = [
        ("train", "trains/shinkansen.toml", "toml"),
        ("bridge", "bridges/alverca.toml", "toml"),
        ("bridge", "bridges/simple_span.toml", "toml"),
        ("wheel", "contact/profiles/S1002_mbench.txt", "txt"),
        ("rail", "contact/profiles/UIC60_mbench.txt", "txt"),
    ];
    for (kind, src, ext) in sources {
        let text = shipped(src);
        let n = if kind == "bridge" { 20 } else { 40 };
        for i in 0..n {
            let file = dir.join(format!("{kind}_{i}_mutant.{ext}"));
            std::fs::write(&file, mutate(&text, &mut rng)).unwrap();
            let f = file.to_str().unwrap();
            let set = format!("{kind}.file={f}");
            let args: Vec<&str> = match kind {
                "train" | "bridge" => vec!["monolithic", "--set", &set, "--stop", "0.002", "--out", &out_s],
                "wheel" => vec!["contact-geometry", "--wheel", f, "--y-to", "0.002", "--out", &out_s],
                _ => vec!["contact-geometry", "--rail", f, "--y-to", "0.002", "--out", &out_s],
            };
            match check_run(&args, &file) {
                Err(v) => failures.push(v),
                Ok(code) => {
                    exits[code] += 1;
                    let _ = std::fs::remove_file(&file);
                }
            }
        }
    }
    eprintln!("{} mutants accepted, {} refused with status 1 naming the file, {} violations", exits[0], exits[1], failures.len());
    // The mutations reach the checks: most mutants are refused.
    assert!(exits[1] > exits[0], "{exits:?}");
    assert!(failures.is_empty(), "{} of the mutants failed:\n{}", failures.len(), failures.join("\n\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn dist(name: &str) -> PathBuf {
    let p = repo().join("dist").join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first (scripts/test.sh does)", p.display());
    p
}

/// The scenario of the mutants: one car on the v1 span for 5 ms, every section of a scenario file
/// given (train, track, bridge, earthquake, wind, run), the units by absolute path.
fn base_scenario() -> String {
    format!(
        r#"description = "mutant base: 1 car, v1 span, earthquake and gust, 5 ms"

[train]
unit = "{}"
file = "shinkansen"
speed_kmh = 300.0
x_start = -5.0

[track]
irregularity_peak = 0.0025
seed = 3

[bridge]
unit = "{}"
length = 21.0

[earthquake]
ag = 1.05
spectrum_type = 1
direction = "y"
seed = 2
duration = 15.0
delay = 0.5

[wind]
mean = 20.0
spans = [21.0]
peak_span = 1
cars = 1
car_spacing = 25.0
ramp = 0.5

[run]
step = 0.001
stop = 0.005
algorithm = "iqn-ils"
output_interval = 0.0
continue_on_divergence = true
"#,
        dist("train.fmu").display(),
        dist("bridge.fmu").display()
    )
}

/// The sweep of the mutants: the base scenario inline, two speeds, two return periods and their PGA
/// table, two records (8 points; listed only).
fn base_sweep() -> String {
    let scenario = base_scenario().replace("\n[", "\n[scenario.").replacen("description = ", "[scenario]\ndescription = ", 1);
    format!("description = \"mutant sweep\"\nrecords = 2\n\n{scenario}\n[axes]\nspeed_kmh = [250, 300]\nearthquake.return_period = [95, 310]\npga_table = {{ return_period = [95, 150, 225, 310], ag = [0.862, 1.05, 1.25, 1.42] }}\n")
}

/// An input signal CSV: time and both ground accelerations, 5 rows.
const BASE_INPUT: &str = "time,ground.ay,ground.az\n0,0,0\n0.001,0.05,0.01\n0.002,0.1,0.02\n0.003,0.15,0.01\n0.005,0.2,0\n";

/// A connection file: the first wheelset's coupling variables by name, one way and back.
const BASE_CONNECTIONS: &str = "[[connection]]\nfrom = \"train.wheelset[1].x\"\nto = \"bridge.wheelset[1].x\"\n\n[[connection]]\nfrom = \"train.wheelset[1].left.Fz\"\nto = \"bridge.wheelset[1].left.Fz\"\n\n[[connection]]\nfrom = \"bridge.wheelset[1].left.uz\"\nto = \"train.wheelset[1].left.uz\"\n\n[[connection]]\nfrom = \"bridge.wheelset[2].right.vz\"\nto = \"train.wheelset[2].right.vz\"\n";

/// `railbridge` never panics, aborts or runs unbounded on a mutated scenario file, sweep file, input
/// signal CSV, connection file, results CSV (`plot`) or sweep table (`chart`): every run ends with
/// status 0 or 1 with a message naming the file. 40 mutants per kind of file (20 of the scenario and
/// connection files, whose runs load both units) from a fixed seed (the
/// results CSV is a real one written first by a short monolithic run, the sweep table a real one in
/// tests/data); a failing mutant is kept in the scratch folder.
#[test]
fn mutated_scenarios_sweeps_and_csv_files_never_panic_and_name_the_file() {
    let dir = scratch("mutants2");
    let out_dir = dir.join("out");
    let out_csv = dir.join("out.csv");
    let (out_d, out_c) = (out_dir.to_str().unwrap().to_string(), out_csv.to_str().unwrap().to_string());
    // The real results file the plot mutants start from.
    let results = dir.join("results.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_railbridge"))
        .args(["monolithic", "--set", "x_start=-2", "--stop", "0.01", "--out", results.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let kinds: Vec<(&str, String, &str)> = vec![
        ("scenario", base_scenario(), "toml"),
        ("sweep", base_sweep(), "toml"),
        ("input", BASE_INPUT.to_string(), "csv"),
        ("connections", BASE_CONNECTIONS.to_string(), "toml"),
        ("results", std::fs::read_to_string(&results).unwrap(), "csv"),
        ("points", std::fs::read_to_string(repo().join("tests/data/sweep_points.csv")).unwrap(), "csv"),
    ];
    let mut rng = Rng(0x5eed_5678);
    let mut failures = Vec::new();
    let mut exits = [0usize; 2];
    for (kind, text, ext) in &kinds {
        // The unmutated file runs; the runs that load both units (slow to start) get fewer mutants.
        let n = if matches!(*kind, "scenario" | "connections") { 20 } else { 40 };
        for i in 0..=n {
            let name = if i == 0 { format!("{kind}_base.{ext}") } else { format!("{kind}_{i}_mutant.{ext}") };
            // The chart reads DIR/points.csv: one folder per mutant.
            let file = if *kind == "points" {
                let d = dir.join(format!("chart_{i}"));
                std::fs::create_dir_all(&d).unwrap();
                d.join("points.csv")
            } else {
                dir.join(&name)
            };
            std::fs::write(&file, if i == 0 { text.clone() } else { mutate(text, &mut rng) }).unwrap();
            let f = file.to_str().unwrap().to_string();
            let parent = file.parent().unwrap().to_str().unwrap().to_string();
            let stem = dir.join("plot").to_str().unwrap().to_string();
            let (train, bridge) = (dist("train.fmu").display().to_string(), dist("bridge.fmu").display().to_string());
            let args: Vec<&str> = match *kind {
                "scenario" => vec!["run", &f, "--out", &out_d, "--no-plot"],
                "sweep" => vec!["sweep", &f, "--list", "--out", &out_d],
                "input" => vec!["monolithic", "--input", &f, "--set", "x_start=-2", "--stop", "0.004", "--out", &out_c],
                "connections" => vec!["cosim", "--train", &train, "--bridge", &bridge, "--connections", &f, "--stop", "0.002", "--out", &out_c],
                "results" => vec!["plot", &f, "--signal", "max.nadal", "--signal", "bogie[1].unloading", "--out", &stem],
                _ => vec!["chart", &parent],
            };
            match check_run(&args, &file) {
                Err(v) => failures.push(v),
                Ok(code) if i == 0 => assert_eq!(code, 0, "the unmutated {kind} file is refused: {}", file.display()),
                Ok(code) => {
                    exits[code] += 1;
                    let _ = std::fs::remove_file(&file);
                }
            }
        }
    }
    eprintln!("{} mutants accepted, {} refused with status 1 naming the file, {} violations", exits[0], exits[1], failures.len());
    assert!(exits[1] > exits[0] / 2, "{exits:?}");
    assert!(failures.is_empty(), "{} of the mutants failed:\n{}", failures.len(), failures.join("\n\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}
