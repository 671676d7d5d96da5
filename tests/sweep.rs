//! The study commands end to end: `sweep` (product, order, `--jobs`, `--shard`,
//! bad input), `merge`, `report`; the paper's study; every bundled scene.

mod common;

use common::{RESULT_FIELDS, mechlab, results};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// A fresh directory for one test.
fn tempdir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mechlab-sweep-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The paper scene cut to `seconds` of simulated time, its [sweep] the 18 runs
/// K x kappa x strategy (the machinery under test, not the fair study).
fn short_scene(dir: &Path, seconds: f64) -> PathBuf {
    let text = std::fs::read_to_string(scenes().join("paper_drawer.toml")).unwrap();
    let (head, _) = text
        .split_once("\n[sweep]\n")
        .expect("the paper scene has a [sweep] table");
    let short = head.replace("duration = 240.0", &format!("duration = {seconds}"))
        + "\n[sweep]\n\"robot.stiffness\" = [40.0, 100.0, 200.0]\n\"controller.kappa\" = [5.0, 10.0, 15.0]\n\
           \"controller.strategy\" = [\"hierarchical\", \"conflicting\"]\n";
    assert!(!short.contains("duration = 240.0"), "the paper scene's duration moved");
    let path = dir.join("short.toml");
    std::fs::write(&path, short).unwrap();
    path
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Every file under `dir/series`, by name.
fn series(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir.join("series"))
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

fn column<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    &row[header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))]
}

#[test]
fn sharded_sweeps_merge_into_the_unsharded_results() {
    let dir = tempdir("shards");
    let scene = short_scene(&dir, 0.3);
    let whole = dir.join("whole");
    let (code, _, stderr) = mechlab(&["sweep", s(&scene), "--out", s(&whole)]);
    assert_eq!(code, 1, "short runs do not open: {stderr}");
    let mut shards = Vec::new();
    for k in 0..4 {
        let shard = dir.join(format!("shard{k}"));
        let (code, stdout, stderr) = mechlab(&["sweep", s(&scene), "--shard", &format!("{k}/4"), "--out", s(&shard)]);
        assert_eq!(code, 1, "{stderr}");
        assert!(stdout.contains(&format!("(shard {k}/4 of 18 runs)")), "{stdout}");
        let (_, rows) = results(&shard);
        let expected = if k < 2 { 5 } else { 4 };
        assert_eq!(rows.len(), expected, "shard {k}/4 of 18 runs");
        shards.push(shard);
    }
    let merged = dir.join("merged");
    // Given in any order, the shards merge in run order.
    let mut args = vec!["merge", s(&shards[2]), s(&shards[0]), s(&shards[3]), s(&shards[1])];
    args.extend(["--out", s(&merged)]);
    let (code, stdout, stderr) = mechlab(&args);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(results(&merged), results(&whole));
    assert_eq!(series(&merged), series(&whole));
    assert_eq!(series(&whole).len(), 18);
    // The merged directory is a whole sweep: it reports like one.
    let (code, stdout, stderr) = mechlab(&["report", s(&merged)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stdout.contains("holds shard"), "{stdout}");
    let (_, stdout, _) = mechlab(&["report", s(&shards[1])]);
    assert!(
        stdout.contains("this directory holds shard 1/4 only (5 of 18 runs)"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn results_do_not_depend_on_the_number_of_jobs() {
    let dir = tempdir("jobs");
    let scene = short_scene(&dir, 0.3);
    let (one, two) = (dir.join("one"), dir.join("two"));
    assert_eq!(mechlab(&["sweep", s(&scene), "--jobs", "1", "--out", s(&one)]).0, 1);
    assert_eq!(mechlab(&["sweep", s(&scene), "--jobs", "2", "--out", s(&two)]).0, 1);
    let (header, rows) = results(&one);
    assert_eq!(rows.len(), 18);
    assert_eq!((header, rows), results(&two));
    assert_eq!(series(&one), series(&two));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_product_is_ordered_last_key_fastest_with_over_keys_after_the_file_keys() {
    let dir = tempdir("product");
    let scene = short_scene(&dir, 0.05);
    let out = dir.join("out");
    let (code, stdout, stderr) = mechlab(&[
        "sweep",
        s(&scene),
        "--over",
        "controller.kappa=7,8",
        "--over",
        "robot.initial_q=[0.0,0.6,0.0,-1.3,0.0,0.9,0.0],[0.05, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0]",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 1, "{stderr}");
    let (header, rows) = results(&out);
    let swept = [
        "robot.stiffness",
        "controller.kappa",
        "controller.strategy",
        "robot.initial_q",
    ];
    assert_eq!(header[..4], swept);
    assert_eq!(header[4..], RESULT_FIELDS, "(wall_time_s left out)");
    assert_eq!(rows.len(), 3 * 2 * 2 * 2);
    let mut expected_run = 0;
    for k in ["40.0", "100.0", "200.0"] {
        for kappa in ["7", "8"] {
            for strategy in ["hierarchical", "conflicting"] {
                for q0 in ["0.0", "0.05"] {
                    let row = &rows[expected_run];
                    assert_eq!(&row[..3], [k, kappa, strategy], "run {expected_run}");
                    assert!(
                        row[3].starts_with(&format!("[{q0}, 0.6")),
                        "run {expected_run}: {}",
                        row[3]
                    );
                    assert_eq!(column(&header, row, "run"), expected_run.to_string());
                    assert_eq!(column(&header, row, "strategy"), strategy);
                    let number = |text: &str| text.parse::<f64>().unwrap();
                    assert_eq!(number(column(&header, row, "kappa")), number(kappa));
                    assert_eq!(number(column(&header, row, "stiffness")), number(k));
                    assert_eq!(column(&header, row, "estimator"), "fixed");
                    expected_run += 1;
                }
            }
        }
    }
    // The table on stdout has a line per run.
    assert_eq!(
        stdout
            .lines()
            .filter(|l| l.starts_with("| ") && l.contains(" | 40.0 "))
            .count(),
        8
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(manifest["total_runs"], 24);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_over_shard_and_out_exit_2_naming_the_key_and_write_nothing() {
    let dir = tempdir("bad");
    let scene = short_scene(&dir, 0.05);
    let out = dir.join("out");
    let cases: [(&[&str], &str); 15] = [
        (&["--over", "robot.stiffness=-5,100"], "robot.stiffness"),
        // Linked entries: tables of the same scene keys, each value valid, no key swept twice.
        (
            &[
                "--over",
                r#"pair={"controller.kappa" = 1.0},{"controller.nullspace_gain" = 1.0}"#,
            ],
            "pair",
        ),
        (
            &["--over", r#"pair={"controller.nullspace_gain" = -1.0}"#],
            "controller.nullspace_gain",
        ),
        (&["--over", r#"pair={"controller.strategy" = "conflicting"}"#], "--over"),
        (&["--over", "robot.stifness=5,100"], "robot.stifness"),
        (&["--over", "robot.stiffness=5,,100"], "robot.stiffness"),
        (&["--over", "controller.kappa=[1,2"], "controller.kappa"),
        (
            &["--over", "controller.strategy=hierarchical,sideways"],
            "controller.strategy",
        ),
        (&["--over", "k=1", "--over", "k=2"], "k"),
        (&["--over", "novalue"], "novalue"),
        (&["--shard", "3/3"], "--shard"),
        (&["--shard", "0/0"], "--shard"),
        (&["--shard", "one/two"], "--shard"),
        (&["--shard", "-1/2"], "--shard"),
        (&["--shard", "0/19"], "--shard"),
    ];
    for (args, key) in cases {
        let mut all = vec!["sweep", s(&scene), "--out", s(&out)];
        all.extend(args);
        let (code, stdout, stderr) = mechlab(&all);
        assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
        let expected = format!("error: {}: {key}: ", scene.display());
        assert!(stderr.starts_with(&expected), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // Only the scene file is left: no partial output anywhere.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["short.toml"]);
    // An --out that holds something else is refused.
    let (code, _, stderr) = mechlab(&["sweep", s(&scene), "--out", s(&dir)]);
    assert_eq!(code, 2);
    assert!(
        stderr.starts_with(&format!("error: {}: --out: ", dir.display())),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_new_sweep_replaces_an_earlier_one_in_full() {
    let dir = tempdir("replace");
    let scene = short_scene(&dir, 0.05);
    let out = dir.join("out");
    assert_eq!(mechlab(&["sweep", s(&scene), "--out", s(&out)]).0, 1);
    assert_eq!(series(&out).len(), 18);
    let (code, _, stderr) = mechlab(&["sweep", s(&scene), "--over", "controller.kappa=7", "--out", s(&out)]);
    assert_eq!(code, 1, "{stderr}");
    assert_eq!(results(&out).1.len(), 6);
    assert_eq!(series(&out).len(), 6, "the earlier sweep's series are gone");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn merge_refuses_overlapping_missing_and_mismatched_shards() {
    let dir = tempdir("merge");
    let scene = short_scene(&dir, 0.05);
    let shard = |k: usize, extra: &[&str]| {
        let out = dir.join(format!("shard{k}{}", extra.len()));
        let mut args = vec!["sweep", s(&scene), "--out", s(&out)];
        let spec = format!("{k}/3");
        args.extend(["--shard", spec.as_str()]);
        args.extend(extra);
        assert_eq!(mechlab(&args).0, 1);
        out
    };
    let (a, b, c) = (shard(0, &[]), shard(1, &[]), shard(2, &[]));
    let other = shard(2, &["--over", "controller.kappa=7,8,9"]);
    let (merged, nowhere) = (dir.join("merged"), dir.join("nowhere"));
    let cases: [(Vec<&Path>, &str, &str); 4] = [
        (vec![&a, &b], "shards", "shard 2/3 not given"),
        (vec![&a, &b, &b, &c], "sweep.json", "overlaps"),
        (vec![&a, &b, &other], "sweep.json", "not a shard of the same sweep"),
        (vec![&a, &b, &nowhere], "sweep.json", "cannot read"),
    ];
    for (dirs, key, reason) in cases {
        let mut args = vec!["merge"];
        args.extend(dirs.iter().map(|d| s(d)));
        args.extend(["--out", s(&merged)]);
        let (code, _, stderr) = mechlab(&args);
        assert_eq!(code, 2, "{dirs:?}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.contains(&format!(": {key}: ")),
            "{stderr}"
        );
        assert!(stderr.contains(reason), "{stderr}");
        assert!(!merged.exists());
    }
    // A scene edited between shards is a different sweep.
    let edited = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("mass = 1.2", "mass = 1.3");
    std::fs::write(&scene, edited).unwrap();
    let c_edited = shard(2, &["--jobs", "1"]);
    let (code, _, stderr) = mechlab(&["merge", s(&a), s(&b), s(&c_edited), "--out", s(&merged)]);
    assert_eq!(code, 2);
    assert!(stderr.contains("they differ in the scene file's contents"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Width and height of a PNG, after checking its signature.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    assert_eq!(&bytes[12..16], b"IHDR");
    assert!(
        bytes.len() > 20_000,
        "{} has only {} bytes",
        path.display(),
        bytes.len()
    );
    let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (word(16), word(20))
}

/// One row of `results.csv` as the test reads it (by column name, not through
/// the crate's own record type).
#[derive(Debug)]
struct Row {
    strategy: String,
    outcome: String,
    opening: f64,
    time_to_open: Option<f64>,
    steps: f64,
    estimated: f64,
    measured: f64,
    orientation_error: Option<f64>,
    orientation_error_virtual: Option<f64>,
    sensed: Option<f64>,
    handle_moment: Option<f64>,
    stiffness: String,
    kappa: f64,
    estimator: String,
    gain: Option<f64>,
}

fn rows_of(dir: &Path) -> Vec<Row> {
    let (header, rows) = results(dir);
    rows.iter()
        .map(|r| {
            let text = |name: &str| column(&header, r, name).to_string();
            let number = |name: &str| -> f64 {
                let cell = text(name);
                cell.parse().unwrap_or_else(|e| panic!("{name} = {cell:?}: {e}"))
            };
            let optional = |name: &str| (!text(name).is_empty()).then(|| number(name));
            Row {
                strategy: text("strategy"),
                outcome: text("outcome"),
                opening: number("opening"),
                time_to_open: optional("time_to_open"),
                steps: number("steps"),
                estimated: number("rms_f_perp_estimated"),
                measured: number("rms_f_perp_measured"),
                orientation_error: optional("rms_orientation_error"),
                orientation_error_virtual: optional("rms_orientation_error_virtual"),
                sensed: optional("rms_f_perp_sensed"),
                handle_moment: optional("rms_handle_moment"),
                stiffness: text("stiffness"),
                kappa: number("kappa"),
                estimator: text("estimator"),
                gain: optional("orientation_gain"),
            }
        })
        .collect()
}

/// The estimators the report knows, its label for each, and the paper's
/// (conflicting, hierarchical, reduction) cells.
const ESTIMATORS: [(&str, &str, [&str; 3]); 2] = [
    ("fixed", "fixed d", ["0.580", "0.170", "-70 %"]),
    ("velocity_filter", "velocity filter", ["11.170", "1.540", "-86 %"]),
];

fn label(estimator: &str) -> &str {
    ESTIMATORS.iter().find(|e| e.0 == estimator).map_or(estimator, |e| e.1)
}

/// The estimators among the rows, the paper's order.
fn estimators_in(rows: &[Row]) -> Vec<&'static str> {
    let found: Vec<&'static str> = ESTIMATORS
        .iter()
        .map(|e| e.0)
        .filter(|e| rows.iter().any(|r| r.estimator == *e))
        .collect();
    assert!(
        rows.iter().all(|r| found.contains(&r.estimator.as_str())),
        "an estimator the test does not know"
    );
    found
}

/// A set of runs pooled: the RMS over every step of them,
/// sqrt(sum steps * rms^2 / sum steps).
#[derive(Clone, Copy)]
struct Pooled {
    runs: usize,
    opened: usize,
    estimated: f64,
    measured: f64,
}

fn pooled(runs: &[&Row]) -> Option<Pooled> {
    let steps: f64 = runs.iter().map(|r| r.steps).sum();
    let mean_square = |rms: fn(&Row) -> f64| runs.iter().map(|r| r.steps * rms(r) * rms(r)).sum::<f64>() / steps;
    (steps > 0.0).then(|| Pooled {
        runs: runs.len(),
        opened: runs.iter().filter(|r| r.outcome == "opened").count(),
        estimated: mean_square(|r| r.estimated).sqrt(),
        measured: mean_square(|r| r.measured).sqrt(),
    })
}

fn n3(value: Option<f64>) -> String {
    value.map_or("–".to_string(), |v| format!("{v:.3}"))
}

fn degrees(radians: Option<f64>) -> String {
    radians.map_or("–".to_string(), |r| format!("{:.2}", r.to_degrees()))
}

fn pct(value: Option<f64>) -> String {
    value.map_or("–".to_string(), |v| format!("{v:+.0} %"))
}

/// Hierarchical against conflicting [%].
fn change(conflicting: f64, hierarchical: f64) -> Option<f64> {
    (conflicting > 0.0).then(|| 100.0 * (hierarchical - conflicting) / conflicting)
}

/// (estimator, K as printed, hierarchical run, conflicting run): at each
/// estimator and K (in order of appearance) the two strategies' runs, each in
/// order of kappa, paired in that order.
fn pairs_in(rows: &[Row]) -> Vec<(&'static str, &str, &Row, &Row)> {
    let mut pairs = Vec::new();
    for estimator in estimators_in(rows) {
        let mut stiffnesses: Vec<&str> = Vec::new();
        for r in rows.iter().filter(|r| r.estimator == estimator) {
            if !stiffnesses.contains(&r.stiffness.as_str()) {
                stiffnesses.push(&r.stiffness);
            }
        }
        for k in stiffnesses {
            let of = |strategy: &str| {
                let mut runs: Vec<&Row> = rows
                    .iter()
                    .filter(|r| r.estimator == estimator && r.stiffness == k && r.strategy == strategy)
                    .collect();
                runs.sort_by(|a, b| a.kappa.total_cmp(&b.kappa));
                runs
            };
            for (h, c) in of("hierarchical").into_iter().zip(of("conflicting")) {
                pairs.push((estimator, k, h, c));
            }
        }
    }
    pairs
}

/// The cells of every row of the markdown table whose header line contains
/// `header`, checked to have as many cells as the header.
fn table_cells(md: &str, header: &str) -> Vec<Vec<String>> {
    let cells = |line: &str| -> Vec<String> {
        line.trim()
            .strip_prefix('|')
            .and_then(|l| l.strip_suffix('|'))
            .unwrap_or_else(|| panic!("not a table line: {line}"))
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let mut lines = md.lines().skip_while(|l| !(l.starts_with("| ") && l.contains(header)));
    let head = cells(
        lines
            .next()
            .unwrap_or_else(|| panic!("no table with `{header}` in\n{md}")),
    );
    assert!(lines.next().is_some_and(|l| l.starts_with("| -")), "{md}");
    let rows: Vec<Vec<String>> = lines.take_while(|l| l.starts_with("| ")).map(cells).collect();
    for row in &rows {
        assert_eq!(row.len(), head.len(), "{row:?} under {head:?}");
    }
    rows
}

/// The figure and verdict of each of the paper's five claims for one force,
/// computed from the rows: (1) and (2) the pooled reduction of the matched runs
/// (at most -35 % and -43 %), (3) conflicting / hierarchical at K = 40 and 200
/// (kappa = 10) in [0.8, 1.25] and at least 1.25, (4) at K = 100 the hierarchy
/// at most 0.25 x conflicting at kappa = 5 and higher at 15, conflicting 15 / 5
/// in [0.8, 1.25], (5) the hierarchy slower at K = 200 than at 40.
fn expected_claims(pairs: &[(&str, &str, &Row, &Row)], force: fn(&Row) -> f64) -> Vec<(String, String)> {
    let verdict = |v: Option<bool>| match v {
        Some(true) => "reproduced",
        Some(false) => "not reproduced",
        None => "–",
    };
    let shown = |v: Option<(String, bool)>| match v {
        Some((figure, ok)) => (figure, verdict(Some(ok)).to_string()),
        None => ("–".to_string(), verdict(None).to_string()),
    };
    let reduction = |estimator: &str, threshold: f64| -> Option<(String, bool)> {
        let of_estimator = pairs.iter().filter(|p| p.0 == estimator);
        let all = of_estimator.clone().count();
        let served = of_estimator.filter(|p| p.2.time_to_open.is_some() && p.3.time_to_open.is_some());
        let count = served.clone().count();
        let of = |h: bool| -> Vec<&Row> { served.clone().map(|p| if h { p.2 } else { p.3 }).collect() };
        let value = |runs: &[&Row]| -> Option<f64> {
            let steps: f64 = runs.iter().map(|r| r.steps).sum();
            (!runs.is_empty() && steps > 0.0)
                .then(|| (runs.iter().map(|r| r.steps * force(r).powi(2)).sum::<f64>() / steps).sqrt())
        };
        let (c, h) = (value(&of(false))?, value(&of(true))?);
        let r = change(c, h)?;
        let of_pairs = if count < all {
            format!(" ({count} of {all} pairs, both opened)")
        } else {
            String::new()
        };
        Some((format!("{c:.3} -> {h:.3} N, {r:+.0} %{of_pairs}"), r <= threshold))
    };
    let at = |k: f64, kappa: f64| {
        pairs
            .iter()
            .find(|p| p.0 == "fixed" && p.1.parse::<f64>() == Ok(k) && p.2.kappa == kappa)
            .map(|p| (p.2, p.3))
    };
    let near_equal = |ratio: f64| (0.8..=1.25).contains(&ratio);
    let fig5 = || -> Option<(String, bool)> {
        let ((h40, c40), (h200, c200)) = (at(40.0, 10.0)?, at(200.0, 10.0)?);
        let (r40, r200) = (force(c40) / force(h40), force(c200) / force(h200));
        Some((
            format!(
                "confl. / hier.: K = 40 {:.3} / {:.3} N (x{r40:.2}), K = 200 {:.3} / {:.3} N (x{r200:.2})",
                force(c40),
                force(h40),
                force(c200),
                force(h200)
            ),
            near_equal(r40) && r200 >= 1.25,
        ))
    };
    let fig6 = || -> Option<(String, bool)> {
        let ((h5, c5), (h15, c15)) = (at(100.0, 5.0)?, at(100.0, 15.0)?);
        let (h5, c5, h15, c15) = (force(h5), force(c5), force(h15), force(c15));
        Some((
            format!("hier. {h5:.3} -> {h15:.3} N, confl. {c5:.3} -> {c15:.3} N (κ 5 -> 15)"),
            h5 <= 0.25 * c5 && h15 > h5 && near_equal(c15 / c5),
        ))
    };
    let longer = || -> Option<(String, bool)> {
        let (t40, t200) = (at(40.0, 10.0)?.0.time_to_open?, at(200.0, 10.0)?.0.time_to_open?);
        Some((
            format!("hierarchy {t40:.1} s at K = 40, {t200:.1} s at K = 200"),
            t200 > t40,
        ))
    };
    vec![
        shown(reduction("fixed", -35.0)),
        shown(reduction("velocity_filter", -43.0)),
        shown(fig5()),
        shown(fig6()),
        shown(longer()),
    ]
}

/// Checks every computed cell of the report's tables (and the runs opened, and
/// the verdict line per estimator) against the figures the test computes from
/// the sweep's `results.csv`, at the printed precision.
fn check_report_tables(md: &str, sweep: &Path) {
    let rows = rows_of(sweep);
    let opened = rows.iter().filter(|r| r.outcome == "opened").count();
    let intro = format!("({} runs, {opened} opened)", rows.len());
    assert!(md.contains(&intro), "no `{intro}` in\n{md}");

    // The pooled RMS beside the paper: two lines per estimator.
    let mut expected = Vec::new();
    for estimator in estimators_in(&rows) {
        let paper = ESTIMATORS.iter().find(|e| e.0 == estimator).unwrap().2;
        let of = |strategy: &str| -> Vec<&Row> {
            rows.iter()
                .filter(|r| r.estimator == estimator && r.strategy == strategy)
                .collect()
        };
        let (c, h) = (pooled(&of("conflicting")), pooled(&of("hierarchical")));
        let count = |p: Option<Pooled>| p.map_or("0".to_string(), |p| format!("{} ({})", p.runs, p.opened));
        let runs = format!("{} + {}", count(c), count(h));
        let measured = (c.map(|p| p.measured), h.map(|p| p.measured));
        let estimated = (c.map(|p| p.estimated), h.map(|p| p.estimated));
        for (force, (c, h)) in [("measured", measured), ("estimated", estimated)] {
            let r = match (c, h) {
                (Some(c), Some(h)) => change(c, h),
                _ => None,
            };
            expected.push(vec![
                label(estimator).to_string(),
                force.to_string(),
                runs.clone(),
                n3(c),
                n3(h),
                pct(r),
                paper[0].to_string(),
                paper[1].to_string(),
                paper[2].to_string(),
            ]);
        }
    }
    assert_eq!(table_cells(md, "paper: conflicting [N]"), expected, "the pooled table");

    // Both strategies at every matched pair, and the verdict line per estimator.
    let pairs = pairs_in(&rows);
    let mut expected = Vec::new();
    for estimator in estimators_in(&rows) {
        let (mut matched, mut lower, mut lower_per_speed, mut count, mut both_opened) = (0, 0, 0, 0, 0);
        let mut unserved = Vec::new();
        for &(_, k, h, c) in pairs.iter().filter(|p| p.0 == estimator) {
            if h.time_to_open.is_none() || c.time_to_open.is_none() {
                unserved.push(format!("K = {k}, κ = {} / {}", h.kappa, c.kappa));
            }
            let mismatch = match (h.time_to_open, c.time_to_open) {
                (Some(th), Some(tc)) if th > 0.0 => Some(100.0 * (tc - th) / th),
                _ => None,
            };
            // Per unit mean opening speed, for a run that opened.
            let per_speed = |r: &Row| r.time_to_open.map(|t| r.measured * t / r.opening.abs());
            let both = |f: &dyn Fn(&Row) -> String| format!("{} / {}", f(h), f(c));
            count += 1;
            matched += usize::from(mismatch.is_some_and(|m| m.abs() <= 10.0));
            lower += usize::from(h.measured < c.measured);
            if let (Some(ph), Some(pc)) = (per_speed(h), per_speed(c)) {
                both_opened += 1;
                lower_per_speed += usize::from(ph < pc);
            }
            expected.push(vec![
                label(estimator).to_string(),
                k.to_string(),
                both(&|r| r.kappa.to_string()),
                both(&|r| r.gain.map_or("–".to_string(), |g| g.to_string())),
                both(&|r| r.time_to_open.map_or("not opened".to_string(), |t| format!("{t:.1}"))),
                pct(mismatch),
                both(&|r| degrees(r.orientation_error)),
                both(&|r| degrees(r.orientation_error_virtual)),
                both(&|r| format!("{:.3}", r.estimated)),
                both(&|r| format!("{:.3}", r.measured)),
                both(&|r| n3(r.sensed)),
                both(&|r| n3(r.handle_moment)),
                both(&|r| per_speed(r).map_or("–".to_string(), |p| format!("{p:.1}"))),
            ]);
        }
        let unserved = if unserved.is_empty() {
            String::new()
        } else {
            format!(
                " Pairs with a run that did not open (this estimator cannot serve them): {}.",
                unserved.join("; ")
            )
        };
        let verdict = format!(
            "{}: times to open matched within 10 % in {matched} of {count} pairs; the hierarchy has the lower measured \
             RMS in {lower} and the lower measured RMS per unit speed in {lower_per_speed} of the {both_opened} in which both opened.{unserved}",
            label(estimator)
        );
        assert!(md.lines().any(|l| l == verdict), "no line `{verdict}` in\n{md}");
    }
    assert_eq!(table_cells(md, "time mismatch"), expected, "the pairs table");

    // The claims: the figure and verdict for each force.
    let claims = table_cells(md, "simulated, estimated");
    assert_eq!(claims.len(), 5, "{md}");
    let (estimated, measured) = (
        expected_claims(&pairs, |r| r.estimated),
        expected_claims(&pairs, |r| r.measured),
    );
    for (i, row) in claims.iter().enumerate() {
        assert!(row[0].starts_with(&format!("({})", i + 1)), "{row:?}");
        assert_eq!(
            [&row[3], &row[4]],
            [&estimated[i].0, &estimated[i].1],
            "claim {}, estimated",
            i + 1
        );
        assert_eq!(
            [&row[5], &row[6]],
            [&measured[i].0, &measured[i].1],
            "claim {}, measured",
            i + 1
        );
        assert_eq!(row[7], "(no ablation given)");
    }
}

/// A figure's pixels, decoded.
fn pixels(path: &Path) -> image::RgbImage {
    assert_eq!(png_size(path), (1400, 900), "{}", path.display());
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8()
}

/// The variance of the pixels' grey level (0-255).
fn grey_variance(image: &image::RgbImage) -> f64 {
    let grey: Vec<f64> = image
        .pixels()
        .map(|p| (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0)
        .collect();
    let mean = grey.iter().sum::<f64>() / grey.len() as f64;
    grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / grey.len() as f64
}

/// Which series colour a pixel has: 0 for the first curve's blue (31, 119, 180),
/// 1 for the second's red (214, 39, 40), `None` for white, grey and black
/// (background, grid, axes, text). Blends with white keep their hue.
fn series_colour(p: &image::Rgb<u8>) -> Option<usize> {
    let [r, g, b] = p.0.map(i32::from);
    let spread = r.max(g).max(b) - r.min(g).min(b);
    (spread >= 40).then_some(if b > r { 0 } else { 1 })
}

/// Checks a figure for content: not blank, and in each of its four panels
/// curves that span most of the time axis. Thresholds measured on the report
/// test's four figures (runs of 1 s):
/// - the grey level's variance: 1347-1464 (0 for a blank image); asserted
///   above 500;
/// - the share of a panel's 700 pixel columns that hold a curve's colour:
///   0.74-0.83 (the plot area is about 612 px wide and the curves end at
///   1 / 1.05 of its x range: 0.83); asserted at least 0.5;
/// - the second (red) curve alone: at least 0.66 in every panel; asserted 0.4;
/// - the first (blue) one is hidden wherever the red one lies on it (down to
///   0.08 in a panel), but covers at least 0.75 in its best panel; asserted 0.5.
fn check_figure(image: &image::RgbImage, what: &str) {
    let variance = grey_variance(image);
    assert!(variance > 500.0, "{what}: grey-level variance {variance:.1}");
    let (blue, red) = (curve_extent(image, Some(0)), curve_extent(image, Some(1)));
    let either = curve_extent(image, None);
    for panel in 0..4 {
        assert!(
            either[panel] >= 0.5,
            "{what}: curves over {:.2} of panel {panel}",
            either[panel]
        );
        assert!(
            red[panel] >= 0.4,
            "{what}: the second curve over {:.2} of panel {panel}",
            red[panel]
        );
    }
    let best = blue.iter().copied().fold(0.0, f64::max);
    assert!(best >= 0.5, "{what}: the first curve over {best:.2} of a panel at most");
}

/// The panels of a figure, 2 x 2 under the title: for each, the share of its
/// pixel columns in which the series colour `colour` appears (`None`: either).
fn curve_extent(image: &image::RgbImage, colour: Option<usize>) -> [f64; 4] {
    let (w, h) = image.dimensions();
    let mut extent = [0.0; 4];
    for (panel, share) in extent.iter_mut().enumerate() {
        let (column, row) = (panel as u32 % 2, panel as u32 / 2);
        let xs = column * w / 2..(column + 1) * w / 2;
        let ys = row * h / 2..(row + 1) * h / 2;
        let columns = xs
            .clone()
            .filter(|&x| {
                ys.clone().any(|y| {
                    let found = series_colour(image.get_pixel(x, y));
                    found.is_some() && (colour.is_none() || found == colour)
                })
            })
            .count();
        *share = columns as f64 / xs.len() as f64;
    }
    extent
}

#[test]
fn report_prints_the_tables_and_draws_the_figures() {
    let dir = tempdir("report");
    let scene = short_scene(&dir, 1.0);
    let sweep = dir.join("sweep");
    let (code, _, stderr) = mechlab(&[
        "sweep",
        s(&scene),
        "--over",
        "controller.estimator.kind=fixed,velocity_filter",
        "--out",
        s(&sweep),
    ]);
    assert_eq!(code, 1, "{stderr}");
    let figures = dir.join("figures");
    let (code, stdout, stderr) = mechlab(&["report", s(&sweep), "--out", s(&figures)]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(std::fs::read_to_string(figures.join("report.md")).unwrap(), stdout);
    for needle in [
        "| fixed d         | measured  | 9 (0) + 9 (0) |",
        "| fixed d         | estimated |",
        "| velocity filter | measured  |",
        "0.580 |                   0.170 |            -70 % |",
        "11.170 |                   1.540 |            -86 % |",
        "fixed d: times to open matched within 10 % in",
        "velocity filter: times to open matched within 10 % in",
        "| (1) fixed d: RMS reduction",
        "| (5) higher K -> longer execution",
        "![Fig. 5",
    ] {
        assert!(stdout.contains(needle), "no `{needle}` in\n{stdout}");
    }
    // One line per (estimator, K, kappa) in the pairs table (pairs of equal kappa here).
    let pair_rows = stdout
        .lines()
        .filter(|l| l.starts_with("| fixed d") || l.starts_with("| velocity filter"))
        .count();
    assert_eq!(pair_rows, 4 + 18);
    check_report_tables(&stdout, &sweep);
    let mut drawn = Vec::new();
    for file in [
        "fig5.png",
        "fig6.png",
        "fig5_velocity_filter.png",
        "fig6_velocity_filter.png",
    ] {
        let image = pixels(&figures.join(file));
        check_figure(&image, file);
        drawn.push((file, image));
    }
    // No two figures alike: measured, 302,886 to 329,239 pixels below the
    // title (24-26 % of the image) differ between any two; asserted 5 %.
    for (i, (a, first)) in drawn.iter().enumerate() {
        for (b, second) in &drawn[i + 1..] {
            let differ = first
                .enumerate_pixels()
                .zip(second.pixels())
                .filter(|((_, y, p), q)| *y >= 60 && p != q)
                .count();
            assert!(differ > 1400 * 900 / 20, "{a} and {b} differ in {differ} pixels only");
        }
    }

    // Without the runs a figure needs, the report says so and draws nothing.
    let partial = dir.join("partial");
    let (code, _, _) = mechlab(&[
        "sweep",
        s(&scene),
        "--over",
        "robot.stiffness=100",
        "--out",
        s(&partial),
    ]);
    assert_eq!(code, 1);
    let (code, stdout, stderr) = mechlab(&["report", s(&partial)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("fig5.png not drawn: the sweep has no pair of a hierarchical run with K = 40"),
        "{stderr}"
    );
    assert!(stdout.contains("fig5.png not drawn"), "{stdout}");
    assert!(!partial.join("fig5.png").exists());
    check_figure(&pixels(&partial.join("fig6.png")), "partial/fig6.png");

    let (code, _, stderr) = mechlab(&["report", s(&dir)]);
    assert_eq!(code, 2);
    assert!(
        stderr.starts_with(&format!("error: {}: sweep.json: ", dir.display())),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The paper's protocol with fixed d: every run opens; the rows alternate the
/// hierarchy and the conflicting strategy at the same K and kappa, and the
/// conflicting strategy opens faster (eq. 10 leaves the arm softer along d).
#[test]
fn paper_sweep_opens_every_run_with_both_strategies_at_equal_k_and_kappa() {
    let dir = tempdir("paper");
    let out = dir.join("paper");
    let scene = scenes().join("paper_drawer.toml");
    let text = std::fs::read_to_string(&scene).unwrap();
    let fixed = text
        .lines()
        .find(|l| l.trim_start().starts_with("{ kind = \"fixed\""))
        .expect("the paper sweep's fixed estimator")
        .trim()
        .trim_end_matches(',');
    let over = format!("controller.estimator={fixed}");
    let (code, stdout, stderr) = mechlab(&["sweep", s(&scene), "--out", s(&out), "--over", &over]);
    assert!(code == 0 || code == 1, "{stderr}");
    let (header, rows) = results(&out);
    assert_eq!(rows.len(), 18);
    // The linked entry `compared` gives one column per key it sets.
    assert_eq!(
        header[..5],
        [
            "controller.estimator",
            "robot.stiffness",
            "controller.kappa",
            "controller.strategy",
            "controller.orientation_gain"
        ]
    );
    let not_opened: Vec<&str> = rows
        .iter()
        .filter(|r| column(&header, r, "outcome") != "opened")
        .map(|r| column(&header, r, "run"))
        .collect();
    assert!(not_opened.is_empty(), "runs {not_opened:?} did not open:\n{stdout}");
    assert_eq!(code, 0);
    let time = |row: &[String]| -> f64 { column(&header, row, "time_to_open").parse().unwrap() };
    for pair in rows.chunks(2) {
        assert_eq!(column(&header, &pair[0], "strategy"), "hierarchical");
        assert_eq!(column(&header, &pair[1], "strategy"), "conflicting");
        for key in ["robot.stiffness", "controller.kappa"] {
            assert_eq!(column(&header, &pair[0], key), column(&header, &pair[1], key));
        }
        let (t_h, t_c) = (time(&pair[0]), time(&pair[1]));
        assert!(t_c < t_h, "{t_c} s against {t_h} s:\n{stdout}");
    }
    // The report's tables of opened runs, matched times and all, from results.csv.
    let (code, report, stderr) = mechlab(&["report", s(&out)]);
    assert_eq!(code, 0, "{stderr}");
    check_report_tables(&report, &out);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each bundled scene's peak measured grasp force [N] and time to open [s] with
/// its own settings, as measured (19 Dec 2026). Every peak is at most 18 % of
/// the scenes' `stop.max_force` of 100 N.
const BUNDLED: [(&str, f64, f64); 7] = [
    ("cabinet_door", 2.959, 26.119),
    ("cabinet_drawer", 2.165, 34.951),
    ("door", 8.647, 44.78),
    ("drawer", 4.331, 18.413),
    ("drawer_vertical", 11.905, 33.713),
    ("microwave", 18.055, 52.888),
    ("paper_drawer", 11.990, 35.45),
];

/// Every bundled scene opens with its own settings: its peak measured grasp
/// force within 1.7x of the value measured (up or down, so at most 31 N, under a
/// third of `stop.max_force`), its time to open within 20 % of the value
/// measured, and its `--json` summary consistent.
#[test]
fn every_bundled_scene_opens_below_its_force_limit() {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(scenes())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        BUNDLED.map(|b| b.0),
        "the bundled scenes (measure a new one for BUNDLED)"
    );
    for (path, (name, measured_peak, measured_time)) in paths.iter().zip(BUNDLED) {
        let (code, stdout, stderr) = mechlab(&["run", s(path), "--json"]);
        let summary: serde_json::Value =
            serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{name}: {e}: {stdout}{stderr}"));
        assert_eq!(summary["outcome"], "opened", "{name}: {summary}");
        assert_eq!(code, 0);
        let scene: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
        assert_eq!(summary["scene"].as_str(), scene["name"].as_str(), "{name}");
        let max_force = scene["stop"]["max_force"]
            .as_float()
            .expect("every bundled scene sets stop.max_force");
        let target = scene["stop"]["opening"]
            .as_float()
            .expect("every bundled scene sets stop.opening");
        // sim.dt defaults to 1 ms.
        let dt = scene["sim"].get("dt").map_or(0.001, |dt| dt.as_float().unwrap());
        let number = |key: &str| {
            summary[key]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: {key} = {}", summary[key]))
        };
        let (peak, time, sim_time) = (
            number("peak_force_measured"),
            number("time_to_open"),
            number("sim_time"),
        );
        assert!(
            peak <= 1.7 * measured_peak && peak >= measured_peak / 1.7,
            "{name}: peak {peak} N, measured {measured_peak} N"
        );
        assert!(1.7 * measured_peak < max_force / 3.0, "{name}: limit {max_force} N");
        assert!(
            (time - measured_time).abs() <= 0.2 * measured_time,
            "{name}: opened after {time} s, measured {measured_time} s"
        );
        // An opened run ends at the step the opening reaches the target (within 1e-4).
        assert_eq!(time, sim_time, "{name}: time_to_open and sim_time");
        let steps = summary["steps"].as_u64().unwrap();
        assert!(
            (steps as f64 * dt - sim_time).abs() <= 1e-9 * sim_time,
            "{name}: {steps} steps of {dt} s in {sim_time} s"
        );
        let opening = number("opening");
        assert!(
            opening >= target - 1e-4 && opening <= target + 1e-3,
            "{name}: opening {opening}, target {target}"
        );
        let (estimated, measured) = (number("rms_f_perp_estimated"), number("rms_f_perp_measured"));
        for (key, rms) in [("estimated", estimated), ("measured", measured)] {
            assert!(rms.is_finite() && rms >= 0.0, "{name}: rms_f_perp_{key} = {rms}");
        }
        assert!(measured <= peak, "{name}: RMS {measured} N above the peak {peak} N");
        let orientation = &summary["rms_orientation_error"];
        assert!(
            orientation.is_null() || orientation.as_f64().is_some_and(|e| e.is_finite() && e >= 0.0),
            "{name}: rms_orientation_error = {orientation}"
        );
    }
}
