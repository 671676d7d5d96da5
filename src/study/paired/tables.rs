//! The tables of `mechlab compare`: outcomes per class with the exact sign test
//! of the discordant pairs (McNemar's), the scenes where only one study opened,
//! paired differences (B - A) of the key figures with the sign test and the
//! Wilcoxon signed-rank test, and every scene side by side.

use crate::run::Outcome;
use crate::study::paired::{Pair, Side};
use crate::study::stats::{median, sign_test, wilcoxon};
use crate::study::store::RunRecord;
use crate::study::table::markdown_text;
use crate::study::table::{Align, Cell, Table};

/// A figure compared pair by pair.
struct Metric {
    name: &'static str,
    id: &'static str,
    digits: usize,
    value: fn(&RunRecord) -> Option<f64>,
    /// Its unit differs between classes (m or rad): not pooled over them.
    per_class: bool,
}

const METRICS: [Metric; 6] = [
    Metric {
        name: "time to open [s] (pairs where both opened)",
        id: "time_to_open_s",
        digits: 2,
        value: |r| r.time_to_open,
        per_class: false,
    },
    Metric {
        name: "final opening [m or rad] (per class)",
        id: "opening",
        digits: 4,
        value: |r| Some(r.opening),
        per_class: true,
    },
    Metric {
        name: "peak grasp force measured [N]",
        id: "peak_force_measured_n",
        digits: 2,
        value: |r| Some(r.peak_force_measured),
        per_class: false,
    },
    Metric {
        name: "RMS f_perp measured [N]",
        id: "rms_f_perp_measured_n",
        digits: 3,
        value: |r| Some(r.rms_f_perp_measured),
        per_class: false,
    },
    Metric {
        name: "RMS f_perp estimated [N]",
        id: "rms_f_perp_estimated_n",
        digits: 3,
        value: |r| Some(r.rms_f_perp_estimated),
        per_class: false,
    },
    Metric {
        name: "RMS f_perp sensed [N]",
        id: "rms_f_perp_sensed_n",
        digits: 3,
        value: |r| r.rms_f_perp_sensed,
        per_class: false,
    },
];

/// The file names of the tables.
pub const FILES: [&str; 4] = ["outcomes.csv", "only_one_opened.csv", "differences.csv", "scenes.csv"];

fn opened(r: &RunRecord) -> bool {
    r.outcome == Outcome::Opened
}

fn outcome_name(r: &RunRecord) -> String {
    format!("{:?}", r.outcome).to_lowercase()
}

/// A p-value cell: shown to 3 significant digits (or in exponent form when tiny).
fn p_cell(p: f64) -> Cell {
    Cell {
        shown: if p < 1e-3 {
            format!("{p:.2e}")
        } else {
            format!("{p:.3}")
        },
        fields: vec![p.to_string()],
    }
}

/// The classes of the pairs in order, then "all" (when there is more than one class).
fn classes(pairs: &[Pair]) -> Vec<String> {
    let mut classes: Vec<String> = pairs.iter().map(|p| p.class.clone()).collect();
    classes.sort();
    classes.dedup();
    if classes.len() > 1 {
        classes.push("all".to_string());
    }
    classes
}

fn in_class<'a>(pairs: &'a [Pair], class: &'a str) -> impl Iterator<Item = &'a Pair> + 'a {
    pairs.iter().filter(move |p| class == "all" || p.class == class)
}

fn outcomes_table(a: &[RunRecord], b: &[RunRecord], pairs: &[Pair]) -> Table {
    let mut table = Table::new()
        .column("class", Align::Left)
        .column("pairs", Align::Right)
        .column_csv("opened A", Align::Right, ["opened_a"])
        .column_csv("opened B", Align::Right, ["opened_b"])
        .column_csv("both", Align::Right, ["both"])
        .column_csv("only A", Align::Right, ["only_a"])
        .column_csv("only B", Align::Right, ["only_b"])
        .column_csv("neither", Align::Right, ["neither"])
        .column_csv("sign test p (only A vs only B)", Align::Right, ["sign_test_p"]);
    for class in classes(pairs) {
        let (mut n, mut both, mut only_a, mut only_b, mut neither) = (0, 0, 0, 0, 0);
        for p in in_class(pairs, &class) {
            n += 1;
            match (opened(&a[p.a]), opened(&b[p.b])) {
                (true, true) => both += 1,
                (true, false) => only_a += 1,
                (false, true) => only_b += 1,
                (false, false) => neither += 1,
            }
        }
        let count = |k: usize| Cell::text(k.to_string());
        table.row(vec![
            Cell::text(class.clone()),
            count(n),
            count(both + only_a),
            count(both + only_b),
            count(both),
            count(only_a),
            count(only_b),
            count(neither),
            p_cell(sign_test(only_b, only_a)),
        ]);
    }
    table
}

fn only_one_table(a: &[RunRecord], b: &[RunRecord], pairs: &[Pair]) -> Table {
    let mut table = Table::new()
        .column("scene", Align::Left)
        .column("class", Align::Left)
        .column_csv("opened by", Align::Left, ["opened_by"])
        .column_csv("outcome A", Align::Left, ["outcome_a"])
        .column_csv("outcome B", Align::Left, ["outcome_b"])
        .column_csv("time to open A [s]", Align::Right, ["time_to_open_a_s"])
        .column_csv("time to open B [s]", Align::Right, ["time_to_open_b_s"])
        .column_csv("why the other did not", Align::Left, ["reason"]);
    for p in pairs {
        let (ra, rb) = (&a[p.a], &b[p.b]);
        if opened(ra) == opened(rb) {
            continue;
        }
        let (by, other) = if opened(ra) { ("A", rb) } else { ("B", ra) };
        let why = other
            .abort_reason
            .clone()
            .unwrap_or_else(|| format!("{} at opening {:.4}", outcome_name(other), other.opening));
        table.row(vec![
            Cell::text(p.label.clone()),
            Cell::text(p.class.clone()),
            Cell::text(by),
            Cell::text(outcome_name(ra)),
            Cell::text(outcome_name(rb)),
            Cell::number(ra.time_to_open, 2),
            Cell::number(rb.time_to_open, 2),
            Cell::text(why),
        ]);
    }
    table
}

/// Paired differences per class and metric; also whether any is non-zero.
fn differences_table(a: &[RunRecord], b: &[RunRecord], pairs: &[Pair]) -> (Table, bool) {
    let mut table = Table::new()
        .column("class", Align::Left)
        .column("figure", Align::Left)
        .column("pairs", Align::Right)
        .column_csv("median A", Align::Right, ["median_a"])
        .column_csv("median B", Align::Right, ["median_b"])
        .column_csv("median B - A", Align::Right, ["median_difference"])
        .column_csv("B higher", Align::Right, ["b_higher"])
        .column_csv("B lower", Align::Right, ["b_lower"])
        .column_csv("equal", Align::Right, ["equal"])
        .column_csv("sign test p", Align::Right, ["sign_test_p"])
        .column_csv("Wilcoxon p", Align::Right, ["wilcoxon_p", "wilcoxon_exact"]);
    let mut any = false;
    let several = classes(pairs).len() > 1;
    for class in classes(pairs) {
        for metric in METRICS.iter().filter(|m| !(m.per_class && several && class == "all")) {
            let values: Vec<(f64, f64)> = in_class(pairs, &class)
                .filter_map(|p| Some(((metric.value)(&a[p.a])?, (metric.value)(&b[p.b])?)))
                .collect();
            if values.is_empty() {
                continue;
            }
            let differences: Vec<f64> = values.iter().map(|(x, y)| y - x).collect();
            let higher = differences.iter().filter(|d| **d > 0.0).count();
            let lower = differences.iter().filter(|d| **d < 0.0).count();
            any |= higher + lower > 0;
            let signed = wilcoxon(&differences);
            let digits = metric.digits;
            table.row(vec![
                Cell::text(class.clone()),
                Cell {
                    shown: metric.name.to_string(),
                    fields: vec![metric.id.to_string()],
                },
                Cell::text(values.len().to_string()),
                Cell::number(median(values.iter().map(|v| v.0)), digits),
                Cell::number(median(values.iter().map(|v| v.1)), digits),
                Cell::number(median(differences.iter().copied()), digits),
                Cell::text(higher.to_string()),
                Cell::text(lower.to_string()),
                Cell::text((values.len() - higher - lower).to_string()),
                p_cell(sign_test(higher, lower)),
                Cell {
                    shown: p_cell(signed.p).shown + if signed.exact { "" } else { " (normal approx.)" },
                    fields: vec![signed.p.to_string(), signed.exact.to_string()],
                },
            ]);
        }
    }
    (table, any)
}

fn scenes_table(a: &[RunRecord], b: &[RunRecord], pairs: &[Pair]) -> Table {
    let both = |name: &str, id: &str, table: Table| {
        table
            .column_csv(format!("{name} A"), Align::Right, [format!("{id}_a")])
            .column_csv(format!("{name} B"), Align::Right, [format!("{id}_b")])
    };
    let mut table = Table::new().column("scene", Align::Left).column("class", Align::Left);
    table = both("outcome", "outcome", table);
    table = both("time to open [s]", "time_to_open_s", table);
    table = both("peak force [N]", "peak_force_measured_n", table);
    table = both("RMS f_perp meas. [N]", "rms_f_perp_measured_n", table);
    for p in pairs {
        let (ra, rb) = (&a[p.a], &b[p.b]);
        table.row(vec![
            Cell::text(p.label.clone()),
            Cell::text(p.class.clone()),
            Cell::text(outcome_name(ra)),
            Cell::text(outcome_name(rb)),
            Cell::number(ra.time_to_open, 2),
            Cell::number(rb.time_to_open, 2),
            Cell::number(Some(ra.peak_force_measured), 2),
            Cell::number(Some(rb.peak_force_measured), 2),
            Cell::number(Some(ra.rms_f_perp_measured), 3),
            Cell::number(Some(rb.rms_f_perp_measured), 3),
        ]);
    }
    table
}

/// The comparison as markdown, and its tables as CSV files (name, contents).
pub fn render(a: &Side, b: &Side, pairs: &[Pair]) -> (String, Vec<(String, Vec<u8>)>) {
    let (ra, rb) = (a.records(), b.records());
    let outcomes = outcomes_table(ra, rb, pairs);
    let only_one = only_one_table(ra, rb, pairs);
    let (differences, any_difference) = differences_table(ra, rb, pairs);
    let scenes = scenes_table(ra, rb, pairs);
    let mut md = format!(
        "# Comparison: {} (A) vs {} (B)\n\nA: `{}` ({}). B: `{}` ({}). {} pairs: {}.\n\n",
        markdown_text(&a.path().display().to_string()),
        markdown_text(&b.path().display().to_string()),
        markdown_text(&a.path().display().to_string()),
        markdown_text(&a.describe()),
        markdown_text(&b.path().display().to_string()),
        markdown_text(&b.describe()),
        pairs.len(),
        match a {
            Side::Suite(_) => "each scene file (by name and contents) with itself",
            Side::Sweep(_) => "each run with the run of the same values of the keys both sweeps sweep",
        }
    );
    md += &if only_one.is_empty() && !any_difference {
        "No difference: every pair has the same outcome and the same figures.\n\n".to_string()
    } else {
        format!("{} pairs differ in outcome.\n\n", only_one.len())
    };
    let sections = [
        (
            "## Outcomes\n\nPer class: pairs, opened in A and in B, and the exact two-sided sign test of the \
             pairs where only one opened (McNemar's test).\n\n",
            &outcomes,
        ),
        ("## Pairs where only one opened\n\n", &only_one),
        (
            "## Paired differences (B - A)\n\nPer class and figure over the pairs that have it: the medians, \
             the median difference, how many pairs are higher, lower or equal in B, the exact two-sided sign test \
             of higher against lower, and the two-sided Wilcoxon signed-rank test (zeros left out, mean ranks for \
             ties; exact up to 50 differences without ties, else the normal approximation).\n\n",
            &differences,
        ),
        ("## Every pair side by side\n\n", &scenes),
    ];
    for ((heading, table), file) in sections.iter().zip(FILES) {
        md += heading;
        if table.is_empty() {
            md += "None.\n";
        } else {
            md += &table.render();
        }
        md += &format!("\nCSV: [{file}]({file})\n\n");
    }
    let files = [&outcomes, &only_one, &differences, &scenes]
        .iter()
        .zip(FILES)
        .map(|(table, file)| (file.to_string(), table.csv()))
        .collect();
    (md, files)
}
