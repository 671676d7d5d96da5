//! The problems of one description, collected so that one error reports them all.

/// The most problems one error lists; the rest are counted.
pub const MAX_PROBLEMS: usize = 20;

/// Problems found so far, each naming its URDF element.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Problems(Vec<String>);

impl Problems {
    pub fn push(&mut self, problem: impl Into<String>) {
        self.0.push(problem.into());
    }

    /// Records the error of `result`, if any, and gives its value.
    pub fn note<T>(&mut self, result: Result<T, String>) -> Option<T> {
        result.map_err(|problem| self.push(problem)).ok()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `Ok(())` without problems, else all of them on one line (see [`joined`]).
    pub fn into_result(self) -> Result<(), String> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(joined(&self.0))
        }
    }
}

impl Extend<String> for Problems {
    fn extend<I: IntoIterator<Item = String>>(&mut self, problems: I) {
        self.0.extend(problems);
    }
}

/// One problem as it is; several as "N problems: a; b; ..." with at most
/// [`MAX_PROBLEMS`] listed.
pub fn joined(problems: &[String]) -> String {
    match problems {
        [one] => one.clone(),
        many => {
            let listed = many[..many.len().min(MAX_PROBLEMS)].join("; ");
            let more = many.len().saturating_sub(MAX_PROBLEMS);
            let rest = if more > 0 {
                format!("; and {more} more")
            } else {
                String::new()
            };
            format!("{} problems: {listed}{rest}", many.len())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn problems_are_listed_together_up_to_the_stated_count() {
        assert_eq!(Problems::default().into_result(), Ok(()));
        let mut one = Problems::default();
        one.push("link 'a': bad");
        assert_eq!(one.into_result().unwrap_err(), "link 'a': bad");
        let many: Vec<String> = (0..MAX_PROBLEMS + 3).map(|i| format!("p{i}")).collect();
        let text = joined(&many);
        assert!(text.starts_with("23 problems: p0; p1; "), "{text}");
        assert!(text.ends_with("; p19; and 3 more"), "{text}");
    }
}
