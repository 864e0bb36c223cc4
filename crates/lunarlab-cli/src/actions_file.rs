//! Reads an actions file for `--actions`: one action per line.

use std::path::Path;

use anyhow::{bail, Context, Result};
use lunarlab_env::Action;

/// Parses every line of `path` as a discrete action (an integer 0..=3) or,
/// for continuous environments, two floats separated by whitespace. Blank
/// lines and lines starting with `#` are skipped. Errors name the file and
/// line.
pub fn read(path: &Path, continuous: bool) -> Result<Vec<Action>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read actions file {}", path.display()))?;
    let mut actions = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let action = parse_line(line, continuous)
            .with_context(|| format!("{}:{}", path.display(), index + 1))?;
        actions.push(action);
    }
    Ok(actions)
}

fn parse_line(line: &str, continuous: bool) -> Result<Action> {
    let fields: Vec<&str> = line.split_whitespace().collect();
    if continuous {
        let [main, lateral] = fields[..] else {
            bail!("expected two floats (main lateral) for a continuous action");
        };
        let parse = |s: &str| -> Result<f64> {
            let v: f64 = s
                .parse()
                .with_context(|| format!("{s:?} is not a number"))?;
            if !v.is_finite() {
                bail!("{s:?} is not a finite number");
            }
            Ok(v)
        };
        Ok(Action::Continuous([parse(main)?, parse(lateral)?]))
    } else {
        let [single] = fields[..] else {
            bail!("expected one integer 0..=3 for a discrete action (use --continuous for two floats)");
        };
        match single.parse::<u8>() {
            Ok(a) if a <= 3 => Ok(Action::Discrete(a)),
            _ => bail!("{single:?} is not a discrete action: use 0 (noop), 1 (left), 2 (main) or 3 (right)"),
        }
    }
}
