//! Reports of any sweep or suite, `compare` of two studies, and lean traces
//! (`--trace-every`, `--trace-precision`), on studies of runs of about a second.

mod common;

use common::{mechlab, results, scene, scratch};

use std::path::{Path, PathBuf};

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The vertical drawer as a scene of its own: `sets` are `key = value` lines
/// replacing the bundled file's (each key once in it), `class` its class.
fn drawer(dir: &Path, name: &str, class: &str, sets: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(scene("drawer_vertical.toml")).unwrap();
    for (key, value) in sets {
        let line = text
            .lines()
            .find(|l| l.split('=').next().is_some_and(|k| k.trim() == *key))
            .unwrap_or_else(|| panic!("no `{key}` in drawer_vertical.toml"))
            .to_string();
        text = text.replacen(&line, &format!("{key} = {value}"), 1);
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, format!("class = \"{class}\"\n{text}")).unwrap();
    path
}

/// Two light drawers that open within a second (class "light") and a heavy one
/// that has not moved when its 0.3 s run out (class "heavy").
fn scenes(dir: &Path) -> PathBuf {
    let folder = dir.join("scenes");
    std::fs::create_dir_all(&folder).unwrap();
    for (name, mass) in [("a-light", "0.1"), ("b-light", "0.15")] {
        drawer(
            &folder,
            name,
            "light",
            &[("mass", mass), ("opening", "0.005"), ("duration", "1.5")],
        );
    }
    drawer(&folder, "c-heavy", "heavy", &[("duration", "0.3")]);
    folder
}

/// Runs `mechlab suite` of `scenes` into `out` with `extra` arguments.
fn suite(scenes: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["suite", s(scenes), "--out", s(out), "--jobs", "2"];
    args.extend(extra);
    let (code, _, stderr) = mechlab(&args);
    assert_eq!(code, 1, "the heavy drawer does not open: {stderr}");
}

/// A CSV file as header and rows.
fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = reader.headers().unwrap().iter().map(String::from).collect();
    let rows = reader
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn field<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    &row[header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no {name} in {header:?}"))]
}

/// The Wilson score interval written out: (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n).
fn wilson(k: f64, n: f64) -> (f64, f64) {
    let z = 1.959_963_984_540_054_f64;
    let p = k / n;
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    (centre - half, (centre + half).min(1.0))
}

#[test]
fn a_suite_report_has_class_tables_with_wilson_intervals_curves_and_failure_kinds() {
    let dir = scratch("studies-suite-report");
    let scenes = scenes(&dir);
    let out = dir.join("suite");
    suite(&scenes, &out, &["--series-every", "10"]);
    let (code, stdout, stderr) = mechlab(&["report", s(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(std::fs::read_to_string(out.join("report.md")).unwrap(), stdout);
    assert!(stdout.starts_with("# scenes: suite report\n"), "{stdout}");

    // Per class and all, recomputed from results.csv.
    let (header, rows) = results(&out);
    let (table_header, table) = csv_rows(&out.join("by_class.csv"));
    let classes: Vec<&str> = table.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(classes, ["heavy", "light", "all"]);
    for row in &table {
        let members: Vec<&Vec<String>> = rows
            .iter()
            .filter(|r| row[0] == "all" || field(&header, r, "class") == row[0])
            .collect();
        let opened = members
            .iter()
            .filter(|r| field(&header, r, "outcome") == "opened")
            .count();
        assert_eq!(field(&table_header, row, "runs"), members.len().to_string());
        assert_eq!(field(&table_header, row, "opened"), opened.to_string());
        let (low, high) = wilson(opened as f64, members.len() as f64);
        let got = |name: &str| field(&table_header, row, name).parse::<f64>().unwrap();
        assert!((got("opened_rate_low95") - low).abs() < 1e-9, "{row:?}: low {low}");
        assert!((got("opened_rate_high95") - high).abs() < 1e-9, "{row:?}: high {high}");
    }
    // The heavy drawer timed out at rest; the light ones opened.
    let (kinds_header, kinds) = csv_rows(&out.join("failure_kinds.csv"));
    let count = |kind: &str| {
        let row = kinds.iter().find(|r| r[0] == kind).unwrap();
        field(&kinds_header, row, "runs").to_string()
    };
    assert_eq!(count("timeout_stalled"), "1");
    assert_eq!(count("timeout_moving"), "0");
    let (_, failures) = csv_rows(&out.join("failures.csv"));
    assert_eq!(failures.len(), 1);
    assert_eq!(failures[0][0], "c-heavy");
    for class in ["heavy", "light"] {
        let png = out.join(format!("curves_{class}.png"));
        assert!(image::open(&png).is_ok(), "{}", png.display());
        assert!(stdout.contains(&format!("](curves_{class}.png)")), "{stdout}");
    }
    // The suite directory with its report is still a suite's: a new suite replaces it.
    suite(&scenes, &out, &["--series-every", "10"]);
    assert!(!out.join("report.md").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sweep_report_draws_a_heat_map_per_pair_of_axes_and_refuses_what_is_not_a_study() {
    let dir = scratch("studies-sweep-report");
    let fast = drawer(
        &dir,
        "fast",
        "light",
        &[("mass", "0.1"), ("opening", "0.005"), ("duration", "1.5")],
    );
    let out = dir.join("sweep");
    let (code, _, stderr) = mechlab(&[
        "sweep",
        s(&fast),
        "--over",
        "controller.kappa=10,20",
        "--over",
        "mechanism.mass=0.1,0.15",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (code, stdout, stderr) = mechlab(&["report", s(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.starts_with("# drawer_vertical: sweep report\n"), "{stdout}");
    assert!(
        !stdout.contains("The paper's claims"),
        "not the paper's study:\n{stdout}"
    );
    let stem = "heatmap_controller.kappa_x_mechanism.mass";
    let heat = image::open(out.join(format!("{stem}.png"))).unwrap().to_rgb8();
    assert!(heat.width() == 1400 && heat.height() >= 900);
    let (header, cells) = csv_rows(&out.join(format!("{stem}.csv")));
    assert_eq!(cells.len(), 4);
    let (_, rows) = results(&out);
    for cell in &cells {
        assert_eq!(field(&header, cell, "runs"), "1");
        assert_eq!(field(&header, cell, "opened"), "1");
    }
    assert_eq!(rows.len(), 4);
    for file in [
        "by_controller.kappa.csv",
        "by_mechanism.mass.csv",
        "curves.png",
        "failure_kinds.csv",
    ] {
        assert!(out.join(file).is_file(), "{file}");
    }

    // A folder that is no study: exit 2 naming it, nothing written.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let (code, stdout, stderr) = mechlab(&["report", s(&other)]);
    assert_eq!(code, 2);
    assert!(
        stderr.starts_with(&format!("error: {}: sweep.json: not a study", other.display())),
        "{stderr}"
    );
    assert!(stdout.is_empty() && !other.join("report.md").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_of_a_suite_with_itself_reports_no_difference_and_of_another_the_differences() {
    let dir = scratch("studies-compare");
    let scenes = scenes(&dir);
    let (a, again, faster) = (dir.join("a"), dir.join("again"), dir.join("faster"));
    suite(&scenes, &a, &[]);
    suite(&scenes, &again, &[]);
    suite(&scenes, &faster, &["--set", "controller.kappa=20"]);

    for (b, name) in [(&a, "self"), (&again, "again")] {
        let out = dir.join(format!("cmp-{name}"));
        let (code, stdout, stderr) = mechlab(&["compare", s(&a), s(b), "--out", s(&out)]);
        assert_eq!(code, 0, "{stderr}");
        assert!(stdout.contains("No difference"), "{name}:\n{stdout}");
        let (_, only_one) = csv_rows(&out.join("only_one_opened.csv"));
        assert!(only_one.is_empty(), "{name}: {only_one:?}");
        let (header, differences) = csv_rows(&out.join("differences.csv"));
        assert!(!differences.is_empty());
        for row in &differences {
            assert_eq!(
                field(&header, row, "equal"),
                field(&header, row, "pairs"),
                "{name}: {row:?}"
            );
            assert_eq!(field(&header, row, "sign_test_p"), "1");
            assert_eq!(field(&header, row, "wilcoxon_p"), "1");
        }
    }

    // Pulling twice as fast: both light drawers open sooner, the heavy one still not.
    let out = dir.join("cmp-faster");
    let (code, stdout, stderr) = mechlab(&["compare", s(&a), s(&faster), "--out", s(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stdout.contains("No difference"), "{stdout}");
    let (header, differences) = csv_rows(&out.join("differences.csv"));
    let times = differences
        .iter()
        .find(|r| r[0] == "light" && field(&header, r, "figure") == "time_to_open_s")
        .unwrap();
    assert_eq!(field(&header, times, "b_lower"), "2", "{times:?}");
    // Two of two lower: the exact two-sided sign test gives 2 / 2^2.
    assert_eq!(field(&header, times, "sign_test_p"), "0.5");
    let (header, scenes_rows) = csv_rows(&out.join("scenes.csv"));
    let (result_header, rows_a) = results(&a);
    assert_eq!(scenes_rows.len(), rows_a.len());
    for (row, result) in scenes_rows.iter().zip(&rows_a) {
        assert_eq!(
            field(&header, row, "outcome_a"),
            field(&result_header, result, "outcome")
        );
    }

    // Studies over different scenes: exit 2 naming the second, nothing written.
    let fewer = dir.join("fewer");
    std::fs::remove_file(scenes.join("c-heavy.toml")).unwrap();
    let (code, _, stderr) = mechlab(&["suite", s(&scenes), "--out", s(&fewer)]);
    assert_eq!(code, 0, "{stderr}");
    let out = dir.join("cmp-fewer");
    let (code, stdout, stderr) = mechlab(&["compare", s(&a), s(&fewer), "--out", s(&out)]);
    assert_eq!(code, 2);
    assert!(
        stderr.starts_with(&format!("error: {}: suite.json: scenes: ", fewer.display())),
        "{stderr}"
    );
    assert!(stdout.is_empty() && !out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn trace_every_10_writes_a_tenth_of_the_rows_with_the_same_first_and_last_row() {
    let dir = scratch("studies-trace");
    let (full, tenth) = (dir.join("full.csv"), dir.join("tenth.csv"));
    let scene = scene("drawer_vertical.toml");
    let base = ["run", s(&scene), "--set", "sim.duration=0.5"];
    let (code, _, stderr) = mechlab(&[&base[..], &["--trace", s(&full)]].concat());
    assert_eq!(code, 1, "{stderr}");
    let (code, _, stderr) = mechlab(&[&base[..], &["--trace", s(&tenth), "--trace-every", "10"]].concat());
    assert_eq!(code, 1, "{stderr}");
    let (header, all) = csv_rows(&full);
    let (thin_header, thin) = csv_rows(&tenth);
    assert_eq!(header, thin_header);
    // Steps 0, 10, ... and the last.
    let n = all.len();
    assert_eq!(n, 500);
    assert_eq!(thin.len(), (n - 1) / 10 + 1 + usize::from((n - 1) % 10 != 0));
    assert_eq!(thin.first(), all.first());
    assert_eq!(thin.last(), all.last());
    for (k, row) in thin[..thin.len() - 1].iter().enumerate() {
        assert_eq!(row, &all[10 * k], "row {k}");
    }

    // Six significant digits: each number within half a unit of its sixth digit.
    let rounded = dir.join("rounded.csv");
    let (code, _, stderr) = mechlab(&[&base[..], &["--trace", s(&rounded), "--trace-precision", "6"]].concat());
    assert_eq!(code, 1, "{stderr}");
    let (_, short) = csv_rows(&rounded);
    assert_eq!(short.len(), n);
    for (row, exact) in short.iter().zip(&all) {
        for (text, value) in row.iter().zip(exact) {
            let (x, v): (f64, f64) = (text.parse().unwrap(), value.parse().unwrap());
            assert!((x - v).abs() <= 5e-6 * v.abs(), "{text} for {value}");
            let mantissa = text.split('e').next().unwrap();
            let digits = mantissa
                .trim_start_matches(['-', '0', '.'])
                .chars()
                .filter(char::is_ascii_digit)
                .count();
            assert!(digits <= 6, "{text}");
        }
    }
    assert!(std::fs::metadata(&rounded).unwrap().len() < std::fs::metadata(&full).unwrap().len() / 2);

    // A bad value: exit 2 naming the trace and the flag, no file.
    for (flag, value) in [
        ("--trace-every", "0"),
        ("--trace-every", "ten"),
        ("--trace-precision", "18"),
    ] {
        let bad = dir.join("bad.csv");
        let (code, _, stderr) = mechlab(&[&base[..], &["--trace", s(&bad), flag, value]].concat());
        assert_eq!(code, 2, "{flag} {value}");
        assert!(
            stderr.starts_with(&format!("error: {}: {flag}: must be a whole number", bad.display())),
            "{stderr}"
        );
        assert!(!bad.exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
