//! Numbers in the prose tied to the files they come from.
//!
//! The markdown says where each quoted number comes from, in a comment a
//! reader of the source sees (rendered markdown hides it):
//!
//! - `<!-- from: FILE KEY -->` before a number (or a number with its
//!   interval): the numbers written after the marker are the ones KEY holds
//!   in FILE, in order, each to the places written.
//! - `<!-- table from: FILE TEMPLATE -->` before a table: each cell is the
//!   key TEMPLATE with `{row}` the cell's first cell and `{column}` its
//!   column's header. Lines of the comment may rename them: `rows: label =
//!   source label; ...` and `columns: A | B | ...` (one entry a column after
//!   the first; `-` a column that holds no result; `X + Y` a cell holding
//!   both keys' numbers; `@FILE KEY` a key of another file). A cell `-`
//!   must have no value in the source; a cell with its own `from:` marker is
//!   checked by it.
//! - `<!-- every number checked -->` ... `<!-- /every number checked -->`:
//!   every number between them is under a `from:` marker or is one of
//!   [`NOT_RESULTS`] (budgets, seeds, sizes, goals, hyperparameters).
//!
//! A KEY is `/`-separated. In a report's `results.json` (one with
//! `sections`): a table's caption (or the start of it), a row's first cell,
//! a column's header, and optionally `value` or `interval`. In another JSON
//! file: object keys and array indices. In a CSV file: `column=value`
//! filters (`column>=value` for a number), then a column (one row must
//! match), `median first COLUMN by GROUP` (the first value of COLUMN per
//! GROUP, in file order; their median), `count by GROUP` (how many GROUPs
//! the filtered rows hold), or `mean COLUMN` and `sum COLUMN` (over the
//! filtered rows, every one of which must hold a number).
//!
//! A written number is compared with its rounding: `239.3` holds a value in
//! [239.25, 239.35], `71,555` one in [71,554.5, 71,555.5], `55k` one in
//! [54,500, 55,500], and `4.5%` is a fraction (0.045, to 0.0005).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Numbers in a checked stretch of prose that are not results: budgets,
/// seeds, sizes, goals, thresholds and hyperparameters, as written.
pub const NOT_RESULTS: &[&str] = &[
    "2", "3", "4", "5", "10", "17", "20", "50", "100", "101", "200", "240", "0.90", "0.98", "1000",
    "2,500", "5,000", "10,000", "20,000", "25,000", "50,000", "100,000", "300,000", "500,000",
    "10^4", "10^5", "2^38", "2^39", "2^40", "0.5", "1", "0",
];

/// What a key holds: numbers, a text, or nothing (a `-` cell, `null`).
#[derive(Clone, Debug, PartialEq)]
pub enum Found {
    Numbers(Vec<f64>),
    Text(String),
    Nothing,
}

/// A source file as loaded: JSON, or a CSV's header and rows.
#[derive(Clone, Debug)]
pub enum Source {
    Json(serde_json::Value),
    Csv(Vec<String>, Vec<Vec<String>>),
}

/// The source files of the repository at `root`, each loaded once.
#[derive(Clone, Debug)]
pub struct Sources {
    pub root: PathBuf,
    pub files: BTreeMap<String, Source>,
}

impl Sources {
    /// No file loaded yet.
    pub fn new(root: &Path) -> Self {
        Sources {
            root: root.to_path_buf(),
            files: BTreeMap::new(),
        }
    }

    /// `file` (relative to the root), loaded on first use.
    pub fn load(&mut self, file: &str) -> Result<&mut Source, String> {
        if !self.files.contains_key(file) {
            let path = self.root.join(file);
            let text = std::fs::read_to_string(&path).map_err(|e| format!("{file}: {e}"))?;
            let source = if file.ends_with(".json") {
                // Python's json writes `Infinity` and `NaN`: read as no value.
                let text = text
                    .replace("-Infinity", "null")
                    .replace("Infinity", "null");
                let text = text.replace("NaN", "null");
                Source::Json(serde_json::from_str(&text).map_err(|e| format!("{file}: {e}"))?)
            } else if file.ends_with(".csv") {
                read_csv(file, &text)?
            } else {
                return Err(format!("{file}: a source is a .json or a .csv file"));
            };
            self.files.insert(file.to_string(), source);
        }
        Ok(self.files.get_mut(file).unwrap())
    }

    /// What `key` holds in `file`.
    pub fn resolve(&mut self, file: &str, key: &str) -> Result<Found, String> {
        let segments: Vec<&str> = key.split('/').map(str::trim).collect();
        let found = match self.load(file)? {
            Source::Json(v) if v.get("sections").is_some() => report_cell(v, &segments),
            Source::Json(v) => json_path(v, &segments),
            Source::Csv(header, rows) => csv_key(header, rows, &segments),
        };
        found.map_err(|e| format!("{file} {key}: {e}"))
    }
}

fn read_csv(file: &str, text: &str) -> Result<Source, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| format!("{file}: {e}"))?
        .iter()
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| format!("{file}: {e}"))?;
        rows.push(record.iter().map(String::from).collect());
    }
    Ok(Source::Csv(header, rows))
}

/// A JSON value as what it holds.
fn json_found(v: &serde_json::Value) -> Result<Found, String> {
    match v {
        serde_json::Value::Null => Ok(Found::Nothing),
        serde_json::Value::Number(n) => Ok(Found::Numbers(vec![n.as_f64().unwrap()])),
        serde_json::Value::String(s) if s == "-" => Ok(Found::Nothing),
        serde_json::Value::String(s) => Ok(Found::Text(s.clone())),
        serde_json::Value::Array(a) => a
            .iter()
            .map(|x| x.as_f64().ok_or_else(|| format!("{x} is not a number")))
            .collect::<Result<_, _>>()
            .map(Found::Numbers),
        serde_json::Value::Bool(_) | serde_json::Value::Object(_) => Err(format!(
            "{v:.60} is not a number, a list of numbers or a text"
        )),
    }
}

/// The value at `segments` (object keys, array indices) of a JSON file.
fn json_path(v: &serde_json::Value, segments: &[&str]) -> Result<Found, String> {
    let mut at = v;
    for s in segments {
        at = match at {
            serde_json::Value::Array(a) => s.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => at.get(*s),
        }
        .ok_or_else(|| format!("no {s:?}"))?;
    }
    json_found(at)
}

/// A cell of a lunarlab report's table: caption (or its start), row, column,
/// and optionally `value` or `interval` of a measured cell.
fn report_cell(report: &serde_json::Value, segments: &[&str]) -> Result<Found, String> {
    let [caption, row, column, part @ ..] = segments else {
        return Err("a report key is caption/row/column".into());
    };
    let tables: Vec<&serde_json::Value> = report["sections"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|s| s["blocks"].as_array().into_iter().flatten())
        .filter_map(|b| b.get("Table"))
        .filter(|t| {
            t["caption"]
                .as_str()
                .is_some_and(|c| c.starts_with(caption))
        })
        .collect();
    let [table] = tables[..] else {
        return Err(format!("{} tables' captions start so", tables.len()));
    };
    let columns = table["columns"]
        .as_array()
        .ok_or("a table without columns")?;
    let j = columns
        .iter()
        .position(|c| c.as_str().is_some_and(|c| c.eq_ignore_ascii_case(column)))
        .ok_or_else(|| format!("no column {column:?}"))?;
    let cells = table["rows"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|r| r.as_array())
        .find(|r| r[0]["Text"].as_str() == Some(row))
        .ok_or_else(|| format!("no row {row:?}"))?;
    let cell = &cells[j];
    if let Some(m) = cell.get("Measured") {
        let interval = json_found(&m["interval"])?;
        return match (part, interval) {
            ([], Found::Numbers(i)) => Ok(Found::Numbers([vec![f(&m["value"])?], i].concat())),
            (["value"], _) => json_found(&m["value"]),
            (["interval"], i) => Ok(i),
            _ => Err(format!("no part {part:?} of a measured cell")),
        };
    }
    match (cell.get("Number"), cell.get("Text")) {
        (Some(n), _) => json_found(&n["value"]),
        (_, Some(t)) => json_found(t),
        _ => Err(format!(
            "a cell neither measured, a number nor a text: {cell}"
        )),
    }
}

fn f(v: &serde_json::Value) -> Result<f64, String> {
    v.as_f64().ok_or_else(|| format!("{v} is not a number"))
}

/// `column=value` filters, then a column or `median first COLUMN by GROUP`.
fn csv_key(header: &[String], rows: &[Vec<String>], segments: &[&str]) -> Result<Found, String> {
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no column {name:?}"))
    };
    let (last, filters) = segments.split_last().ok_or("an empty key")?;
    let mut kept: Vec<&Vec<String>> = rows.iter().collect();
    for filter in filters {
        let (name, value) = filter
            .split_once('=')
            .ok_or_else(|| format!("{filter:?} is not column=value"))?;
        let (name, at_least) = match name.strip_suffix('>') {
            Some(n) => (n, true),
            None => (name, false),
        };
        let c = col(name)?;
        kept.retain(|r| match at_least {
            true => r[c].parse::<f64>().ok() >= value.parse::<f64>().ok(),
            false => r[c] == value,
        });
    }
    let number = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| format!("{s:?} is not a number"))
    };
    if let Some(group) = last.strip_prefix("count by ") {
        let g = col(group)?;
        let groups: std::collections::BTreeSet<&str> = kept.iter().map(|r| r[g].as_str()).collect();
        return Ok(Found::Numbers(vec![groups.len() as f64]));
    }
    if let Some(found) = mean_or_sum(header, &kept, last) {
        return found;
    }
    if let Some(rest) = last.strip_prefix("median first ") {
        let (column, group) = rest
            .split_once(" by ")
            .ok_or("median first COLUMN by GROUP")?;
        let (c, g) = (col(column)?, col(group)?);
        let mut first = BTreeMap::new();
        for r in &kept {
            first.entry(r[g].as_str()).or_insert(number(&r[c])?);
        }
        let mut v: Vec<f64> = first.into_values().collect();
        v.sort_by(f64::total_cmp);
        return match v.len() {
            0 => Err("no row matches".into()),
            n => Ok(Found::Numbers(vec![(v[(n - 1) / 2] + v[n / 2]) / 2.0])),
        };
    }
    let c = col(last)?;
    match kept[..] {
        [row] if row[c].is_empty() => Ok(Found::Nothing),
        [row] => Ok(Found::Numbers(vec![number(&row[c])?])),
        _ => Err(format!("{} rows match, not one", kept.len())),
    }
}

/// `mean COLUMN` or `sum COLUMN` over `rows`; `None` for another key.
fn mean_or_sum(
    header: &[String],
    rows: &[&Vec<String>],
    key: &str,
) -> Option<Result<Found, String>> {
    let (column, mean) = match (key.strip_prefix("mean "), key.strip_prefix("sum ")) {
        (Some(c), _) => (c, true),
        (_, Some(c)) => (c, false),
        _ => return None,
    };
    let found = (|| {
        let c = header
            .iter()
            .position(|h| h == column)
            .ok_or_else(|| format!("no column {column:?}"))?;
        let values = rows
            .iter()
            .map(|r| {
                r[c].parse::<f64>()
                    .map_err(|_| format!("{:?} is not a number", r[c]))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        if values.is_empty() {
            return Err("no row matches".to_string());
        }
        let sum: f64 = values.iter().sum();
        let n = values.len() as f64;
        Ok(Found::Numbers(vec![if mean { sum / n } else { sum }]))
    })();
    Some(found)
}

/// A number as the prose writes it, with the half of its last place.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    pub text: String,
    pub value: f64,
    pub half_unit: f64,
    pub percent: bool,
    /// Where it ends in the text it was read from.
    pub end: usize,
    pub start: usize,
}

impl Written {
    /// Whether `value` (a fraction if the number is a percentage) rounds to it.
    pub fn holds(&self, value: f64) -> bool {
        let value = if self.percent { 100.0 * value } else { value };
        (value - self.value).abs() <= self.half_unit * (1.0 + 1e-9) + 1e-12
    }
}

/// The numbers written in `text`: `-12.3`, `7,588`, `55k`, `4.5%`, `10^4`
/// (a power, never a result). A number is not part of a word (`k1`, `v3`).
pub fn written_numbers(text: &str) -> Vec<Written> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let word_before = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b"_.^".contains(&b[i - 1]));
        let minus = b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit);
        if word_before || !(b[i].is_ascii_digit() || minus) {
            i += 1;
            continue;
        }
        let (w, end) = read_number(text, i, minus);
        i = end;
        out.extend(w);
    }
    out
}

fn read_number(text: &str, start: usize, minus: bool) -> (Option<Written>, usize) {
    let b = text.as_bytes();
    let digits = |mut j: usize| {
        while b.get(j).is_some_and(u8::is_ascii_digit) {
            j += 1;
        }
        j
    };
    let mut j = digits(start + usize::from(minus));
    while b.get(j) == Some(&b',') && digits(j + 1) == j + 4 {
        j += 4;
    }
    let mut places = 0;
    if b.get(j) == Some(&b'.') && b.get(j + 1).is_some_and(u8::is_ascii_digit) {
        let k = digits(j + 1);
        places = k - j - 1;
        j = k;
    }
    if b.get(j) == Some(&b'^') {
        return (None, digits(j + 1));
    }
    let body = &text[start..j];
    let mut value: f64 = body.replace(',', "").parse().unwrap();
    let mut half_unit = 0.5 * 10f64.powi(-(places as i32));
    let next = b.get(j).copied();
    let after = b.get(j + 1).copied();
    let thousands = next == Some(b'k') && !after.is_some_and(|c| c.is_ascii_alphanumeric());
    if next.is_some_and(|c| c.is_ascii_alphabetic()) && !thousands && next != Some(b'x') {
        return (None, j); // part of a word or a unit like `1e-3`, `2nd`
    }
    if thousands {
        value *= 1000.0;
        half_unit *= 1000.0;
    }
    let percent = next == Some(b'%');
    let end = j + usize::from(thousands || percent);
    let written = Written {
        text: text[start..end].to_string(),
        value,
        half_unit,
        percent,
        start,
        end,
    };
    (Some(written), end)
}

/// A `<!-- NAME: ... -->` comment: where it starts, ends, and its text.
fn comments<'a>(text: &'a str, name: &str) -> Vec<(usize, usize, &'a str)> {
    let open = format!("<!-- {name}");
    let mut out = Vec::new();
    for (at, _) in text.match_indices(&open) {
        if let Some(len) = text[at..].find("-->") {
            out.push((at, at + len + 3, text[at + open.len()..at + len].trim()));
        }
    }
    out
}

/// `FILE KEY` split at the first space.
fn file_and_key(reference: &str) -> Result<(&str, &str), String> {
    reference
        .trim()
        .split_once(' ')
        .map(|(f, k)| (f, k.trim()))
        .ok_or_else(|| format!("{reference:?} is not FILE KEY"))
}

/// Whether `written` (the numbers or text of a cell or a span, from its
/// start) is what `found` holds; `Err` says what differs.
fn matches(written: &str, found: &Found) -> Result<usize, String> {
    let numbers = written_numbers(written);
    match found {
        Found::Nothing => Err("the source has no value here".into()),
        Found::Text(t) => {
            let w = written.trim_start_matches(['*', '_', ' ']);
            match w.starts_with(t.as_str()) {
                true => Ok(written_numbers(t).len()),
                false => Err(format!("the source holds {t:?}")),
            }
        }
        Found::Numbers(v) => {
            for (k, value) in v.iter().enumerate() {
                match numbers.get(k) {
                    Some(n) if n.holds(*value) => {}
                    Some(n) => return Err(format!("{} is not the source's {value}", n.text)),
                    None => return Err(format!("the source's {value} is not written")),
                }
            }
            Ok(v.len())
        }
    }
}

/// What one document's markers check: how many numbers, and the errors.
#[derive(Debug, Default)]
pub struct Checked {
    pub numbers: usize,
    pub errors: Vec<String>,
}

/// Every marker of `doc` (its text `text`) checked against `sources`.
pub fn check(sources: &mut Sources, doc: &str, text: &str) -> Checked {
    let mut out = Checked::default();
    let mut covered = Vec::new();
    for (_, end, reference) in comments(text, "from:") {
        let line = text[..end].lines().count();
        let span = &text[end..];
        let span = &span[..span.find("\n\n").unwrap_or(span.len())];
        let result = file_and_key(reference)
            .and_then(|(file, key)| sources.resolve(file, key))
            .and_then(|found| matches(span, &found));
        match result {
            Ok(n) => {
                out.numbers += n;
                let numbers = written_numbers(span);
                covered.extend(numbers.iter().take(n).map(|w| (end + w.start, end + w.end)));
            }
            Err(e) => out
                .errors
                .push(format!("{doc}:{line}: <!-- from: {reference} -->: {e}")),
        }
    }
    for (start, end, spec) in comments(text, "table from:") {
        let line = text[..start].lines().count() + 1;
        let table = check_table(sources, spec, &text[end..]);
        out.numbers += table.numbers;
        let errors = table.errors.into_iter();
        out.errors
            .extend(errors.map(|e| format!("{doc}:{line}: table: {e}")));
    }
    out.errors.extend(check_regions(doc, text, &covered));
    out
}

/// The rows, columns and key template of a table marker.
struct TableSpec<'a> {
    file: &'a str,
    template: &'a str,
    rows: BTreeMap<&'a str, &'a str>,
    columns: Option<Vec<&'a str>>,
}

fn table_spec(spec: &str) -> Result<TableSpec<'_>, String> {
    let mut lines = spec.lines();
    let (file, template) = file_and_key(lines.next().unwrap_or(""))?;
    let mut out = TableSpec {
        file,
        template,
        rows: BTreeMap::new(),
        columns: None,
    };
    for line in lines.map(str::trim) {
        if let Some(rows) = line.strip_prefix("rows:") {
            for pair in rows.split(';').filter(|p| !p.trim().is_empty()) {
                let (a, b) = pair.split_once('=').ok_or(format!("{pair:?}: not a = b"))?;
                out.rows.insert(a.trim(), b.trim());
            }
        } else if let Some(columns) = line.strip_prefix("columns:") {
            out.columns = Some(columns.split('|').map(str::trim).collect());
        } else if !line.is_empty() {
            return Err(format!("{line:?} is neither rows: nor columns:"));
        }
    }
    Ok(out)
}

/// The cells of the markdown table at the start of `text` (blank lines
/// before it skipped): its header and its rows.
fn table_cells(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let split = |l: &str| -> Vec<String> {
        let l = l.trim();
        l.strip_prefix('|')
            .and_then(|l| l.strip_suffix('|'))
            .unwrap_or(l)
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let mut lines = text
        .lines()
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| l.starts_with('|'));
    let header = lines.next().map(split).unwrap_or_default();
    let rows = lines.skip(1).map(split).collect();
    (header, rows)
}

/// A table marker's cells checked: every cell of every column with a key.
fn check_table(sources: &mut Sources, spec: &str, text: &str) -> Checked {
    let mut out = Checked::default();
    let spec = match table_spec(spec) {
        Ok(s) => s,
        Err(e) => {
            out.errors.push(e);
            return out;
        }
    };
    let (header, rows) = table_cells(text);
    if rows.is_empty() {
        out.errors.push("no table follows the marker".into());
    }
    for row in &rows {
        let label = spec.rows.get(row[0].as_str()).copied().unwrap_or(&row[0]);
        for (j, cell) in row.iter().enumerate().skip(1) {
            let column = match &spec.columns {
                Some(c) => c.get(j - 1).copied().unwrap_or("?"),
                None => header.get(j).map_or("?", String::as_str),
            };
            if column == "-" || cell.contains("<!-- from:") {
                continue;
            }
            match check_cell(sources, &spec, label, column, cell) {
                Ok(n) => out.numbers += n,
                Err(e) => out
                    .errors
                    .push(format!("row {:?}, column {}: {e}", row[0], j + 1)),
            }
        }
    }
    out
}

/// One cell: the numbers of each key of `column` (`A + B`), in order.
fn check_cell(
    sources: &mut Sources,
    spec: &TableSpec,
    row: &str,
    column: &str,
    cell: &str,
) -> Result<usize, String> {
    let mut found = Vec::new();
    for part in column.split(" + ") {
        let (file, key) = match part.strip_prefix('@') {
            Some(reference) => file_and_key(reference)?,
            None => (spec.file, spec.template),
        };
        let key = key.replace("{row}", row).replace("{column}", part);
        let (file, key) = (file.replace("{row}", row), key);
        let value = sources.resolve(&file, &key);
        found.push((format!("{file} {key}"), value));
    }
    if cell == "-" {
        return match found
            .iter()
            .find(|(_, v)| !matches!(v, Ok(Found::Nothing) | Err(_)))
        {
            Some((key, v)) => Err(format!("a - cell, but {key} holds {v:?}")),
            None => Ok(0),
        };
    }
    let keys: Vec<&str> = found.iter().map(|(k, _)| k.as_str()).collect();
    let keys = keys.join(" + ");
    let mut numbers = Vec::new();
    for (_, value) in found {
        match value? {
            Found::Numbers(v) => numbers.extend(v),
            other => return matches(cell, &other).map_err(|e| format!("{keys}: {cell:?}: {e}")),
        }
    }
    let written = written_numbers(cell).len();
    if written != numbers.len() {
        let n = numbers.len();
        return Err(format!(
            "{keys}: {cell:?} writes {written} numbers, the source {n}"
        ));
    }
    matches(cell, &Found::Numbers(numbers)).map_err(|e| format!("{keys}: {cell:?}: {e}"))
}

/// In each `every number checked` stretch, the numbers neither under a
/// `from:` marker (`covered`) nor listed in [`NOT_RESULTS`].
fn check_regions(doc: &str, text: &str, covered: &[(usize, usize)]) -> Vec<String> {
    let mut errors = Vec::new();
    let opens = comments(text, "every number checked");
    for (_, start, _) in opens {
        let Some(len) = text[start..].find("<!-- /every number checked -->") else {
            errors.push(format!(
                "{doc}: an every-number-checked stretch without its end"
            ));
            continue;
        };
        let region = &text[start..start + len];
        let mut skip = Vec::new();
        for (a, b, _) in comments(region, "") {
            skip.push((start + a, start + b));
        }
        for w in written_numbers(region) {
            let (a, b) = (start + w.start, start + w.end);
            let inside = |&(x, y): &(usize, usize)| x <= a && b <= y;
            if covered.iter().any(inside)
                || skip.iter().any(inside)
                || NOT_RESULTS.contains(&w.text.as_str())
            {
                continue;
            }
            let line = text[..a].lines().count();
            errors.push(format!(
                "{doc}:{line}: {} is neither from a source nor a listed non-result",
                w.text
            ));
        }
    }
    errors
}
