//! What a sweep runs: the Cartesian product of swept values, `--over` lists
//! and `--shard` selections.

use std::fmt;

use serde::{Deserialize, Serialize};
use toml::Value;

use crate::scene::{
    Override, check_sweep_entry, key_parts, parse_value, repeated_sweep_key, sweep_entry_keys, sweep_overrides,
};

/// More runs than this in one sweep is taken as a mistake.
pub const MAX_RUNS: usize = 1_000_000;

/// One swept key and the values it takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub key: String,
    pub values: Vec<Value>,
}

impl Axis {
    /// Parses `--over KEY=V1,V2,...`: each value a TOML value or else a string, the
    /// list split at commas outside brackets, braces and quotes.
    pub fn parse_over(text: &str) -> Result<Axis, String> {
        let Override { key, .. } = Override::parse(text)?;
        if key_parts(&key)?[0] == "sweep" {
            return Err("cannot sweep over the sweep table".to_string());
        }
        let (_, list) = text.split_once('=').expect("Override::parse found the `=`");
        let values = split_list(list)?
            .into_iter()
            .map(|item| match item.trim() {
                "" => Err(format!("`{list}` has an empty value; separate values by single commas")),
                item => Ok(parse_value(item)),
            })
            .collect::<Result<Vec<_>, _>>()?;
        check_sweep_entry(&key, &values)?;
        Ok(Axis { key, values })
    }
}

/// Splits at the commas that are not inside brackets, braces or quotes.
fn split_list(text: &str) -> Result<Vec<&str>, String> {
    let mut items = Vec::new();
    let mut depth = 0usize;
    let mut quote: Option<char> = None;
    let mut escaped = false;
    let mut start = 0;
    for (i, c) in text.char_indices() {
        if let Some(q) = quote {
            if escaped {
                escaped = false;
            } else if c == '\\' && q == '"' {
                escaped = true;
            } else if c == q {
                quote = None;
            }
            continue;
        }
        match c {
            '"' | '\'' => quote = Some(c),
            '[' | '{' => depth += 1,
            ']' | '}' => {
                depth = depth
                    .checked_sub(1)
                    .ok_or_else(|| format!("`{text}` closes a bracket it never opened"))?
            }
            ',' if depth == 0 => {
                items.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    if quote.is_some() || depth > 0 {
        return Err(format!("`{text}` has an unclosed quote or bracket"));
    }
    items.push(&text[start..]);
    Ok(items)
}

/// The runs of a sweep: every combination of the axes' values. Run `i` takes the
/// values of the mixed-radix digits of `i`, the last axis varying fastest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Product {
    pub axes: Vec<Axis>,
}

impl Product {
    /// The scene's `[sweep]` axes in file order, then the `--over` axes in command-line
    /// order; an `--over` axis replaces a `[sweep]` axis of the same key in place.
    pub fn new(sweep: &[(String, Vec<Value>)], overs: Vec<Axis>) -> Product {
        let mut axes: Vec<Axis> = sweep
            .iter()
            .map(|(key, values)| Axis {
                key: key.clone(),
                values: values.clone(),
            })
            .collect();
        for over in overs {
            match axes.iter_mut().find(|a| a.key == over.key) {
                Some(axis) => *axis = over,
                None => axes.push(over),
            }
        }
        Product { axes }
    }

    /// The number of runs, or `None` beyond [`MAX_RUNS`].
    pub fn run_count(&self) -> Option<usize> {
        self.axes
            .iter()
            .try_fold(1usize, |n, axis| n.checked_mul(axis.values.len()))
            .filter(|n| *n <= MAX_RUNS)
    }

    /// The swept scene keys, in column order: a linked entry's keys in its place.
    pub fn keys(&self) -> Vec<String> {
        self.axes
            .iter()
            .flat_map(|a| sweep_entry_keys(&a.key, &a.values))
            .collect()
    }

    /// A scene key that two axes set (after `--over` replaced its axis), if any.
    pub fn repeated_key(&self) -> Option<String> {
        repeated_sweep_key(self.axes.iter().map(|a| (a.key.as_str(), a.values.as_slice())))
    }

    /// The index of run `run`'s value on each axis, in axis order.
    pub fn digits(&self, run: usize) -> Vec<usize> {
        let mut rest = run;
        let mut digits: Vec<usize> = self
            .axes
            .iter()
            .rev()
            .map(|axis| {
                let digit = rest % axis.values.len();
                rest /= axis.values.len();
                digit
            })
            .collect();
        digits.reverse();
        digits
    }

    /// The overrides of run `run`, in column order.
    pub fn point(&self, run: usize) -> Vec<Override> {
        let mut rest = run;
        let mut values: Vec<(&Axis, &Value)> = self
            .axes
            .iter()
            .rev()
            .map(|axis| {
                let value = &axis.values[rest % axis.values.len()];
                rest /= axis.values.len();
                (axis, value)
            })
            .collect();
        values.reverse();
        values
            .into_iter()
            .flat_map(|(axis, value)| sweep_overrides(&axis.key, value))
            .collect()
    }
}

/// How a swept value reads in a table or CSV cell: strings bare, the rest as TOML.
pub fn cell(value: &Value) -> String {
    match value {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// `key = value, ...` of one run, for messages.
pub fn describe_point(point: &[Override]) -> String {
    point
        .iter()
        .map(|o| format!("{} = {}", o.key, cell(&o.value)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The part of a product one invocation runs: every `count`-th run from `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole product.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` with 0 <= K < N.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let usage = || format!("`{text}` is not K/N (shard K of N, 0 <= K < N), e.g. 0/4");
        let (k, n) = text.split_once('/').ok_or_else(usage)?;
        let index: usize = k.trim().parse().map_err(|_| usage())?;
        let count: usize = n.trim().parse().map_err(|_| usage())?;
        if count == 0 {
            return Err(format!("`{text}`: the number of shards N must be at least 1"));
        }
        if index >= count {
            return Err(format!(
                "`{text}`: shards are numbered from 0 to N - 1 = {}, so K = {index} is out of range",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }

    /// Whether run `run` is in this shard.
    pub fn holds(&self, run: usize) -> bool {
        run % self.count == self.index
    }

    /// The runs of this shard among `total`, in order.
    pub fn runs(&self, total: usize) -> impl Iterator<Item = usize> + use<> {
        (self.index..total).step_by(self.count)
    }

    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(key: &str, values: &[i64]) -> Axis {
        Axis {
            key: key.to_string(),
            values: values.iter().map(|v| Value::Integer(*v)).collect(),
        }
    }

    #[test]
    fn over_lists_split_outside_brackets_and_quotes() {
        let a = Axis::parse_over(r#"robot.initial_q=[0,1,0],[1, 2, 3] , "a,b",hold,'c,d',5"#).unwrap();
        assert_eq!(a.key, "robot.initial_q");
        let shown: Vec<String> = a.values.iter().map(cell).collect();
        assert_eq!(shown, ["[0, 1, 0]", "[1, 2, 3]", "a,b", "hold", "c,d", "5"]);
        assert!(Axis::parse_over("k=1,,2").is_err());
        assert!(Axis::parse_over("k=[1,2").is_err());
        assert!(Axis::parse_over("k=1]").is_err());
        assert!(Axis::parse_over("novalue").is_err());
        assert!(Axis::parse_over("sweep.x=1").is_err());
    }

    #[test]
    fn the_last_axis_varies_fastest_and_over_replaces_in_place() {
        let sweep = vec![
            ("b".to_string(), vec![Value::Integer(1), Value::Integer(2)]),
            ("a".to_string(), vec![Value::Integer(7)]),
        ];
        let product = Product::new(&sweep, vec![axis("c", &[10, 20, 30]), axis("a", &[5, 6])]);
        assert_eq!(product.keys(), ["b", "a", "c"]);
        assert_eq!(product.run_count(), Some(12));
        let values = |run| -> Vec<i64> {
            product
                .point(run)
                .iter()
                .map(|o| o.value.as_integer().unwrap())
                .collect()
        };
        assert_eq!(values(0), [1, 5, 10]);
        assert_eq!(values(1), [1, 5, 20]);
        assert_eq!(values(3), [1, 6, 10]);
        assert_eq!(values(11), [2, 6, 30]);
        assert_eq!(product.digits(11), [1, 1, 2]);
        assert_eq!(product.digits(3), [0, 1, 0]);
    }

    #[test]
    fn a_linked_entry_sets_its_keys_together_as_columns() {
        let linked = Axis::parse_over(
            r#"pair={"controller.strategy" = "hierarchical", "controller.kappa" = 5.0},{"controller.strategy" = "conflicting", "controller.kappa" = 1.5}"#,
        )
        .unwrap();
        let product = Product::new(&[], vec![axis("robot.stiffness", &[40, 200]), linked]);
        assert_eq!(
            product.keys(),
            ["robot.stiffness", "controller.strategy", "controller.kappa"]
        );
        assert_eq!(product.run_count(), Some(4));
        let cells: Vec<String> = product.point(3).iter().map(|o| cell(&o.value)).collect();
        assert_eq!(cells, ["200", "conflicting", "1.5"]);
        assert_eq!(product.repeated_key(), None);
        let twice = Product::new(&[], vec![axis("controller.kappa", &[1]), product.axes[1].clone()]);
        assert_eq!(twice.repeated_key().as_deref(), Some("controller.kappa"));
        for bad in [
            "pair=1,2",
            r#"pair={"controller.kappa" = 1.0},{"controller.strategy" = "hold"}"#,
            r#"pair={"other" = 1.0}"#,
            "pair={}",
        ] {
            assert!(Axis::parse_over(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shards_partition_the_runs() {
        assert_eq!(Shard::parse("1/3").unwrap().runs(8).collect::<Vec<_>>(), [1, 4, 7]);
        assert_eq!(Shard::WHOLE.runs(3).collect::<Vec<_>>(), [0, 1, 2]);
        for bad in ["3/3", "0/0", "1", "a/2", "-1/2", "1/2/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn absurd_products_are_refused() {
        let big = |key| axis(key, &[0; 1000]);
        assert_eq!(Product::new(&[], vec![big("a"), big("b")]).run_count(), Some(1_000_000));
        assert_eq!(Product::new(&[], vec![big("a"), big("b"), big("c")]).run_count(), None);
    }
}
