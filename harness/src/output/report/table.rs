//! A report table and its three renderings: Markdown (README, GitHub), CSV (other tools: raw
//! numbers at full precision) and LaTeX (papers; booktabs).

use std::fmt::Write as _;

use super::style::display_name;

/// One entry: what people read, what tools read, and whether it is the best of its group.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub display: String,
    /// CSV fields of this entry (a "mean ± std" entry is two numbers to a tool).
    pub raw: Vec<String>,
    pub bold: bool,
}

impl Entry {
    #[must_use]
    pub fn text(text: impl Into<String>) -> Self {
        let text = text.into();
        Self { raw: vec![text.clone()], display: text, bold: false }
    }

    /// A method or variant: shown by its paper name ([`display_name`]), written by its id.
    #[must_use]
    pub fn name(id: &str) -> Self {
        Self { display: display_name(id), raw: vec![id.to_owned()], bold: false }
    }

    /// A number shown rounded to `decimals`.
    #[must_use]
    pub fn number(value: Option<f64>, decimals: usize) -> Self {
        match value {
            Some(v) => Self { display: format!("{v:.decimals$}"), raw: vec![format!("{v:?}")], bold: false },
            None => Self::missing(1),
        }
    }

    /// `mean ± std`, rounded to whole returns as the paper prints them.
    #[must_use]
    pub fn mean_std(value: Option<(f64, f64)>) -> Self {
        Self::decimals_mean_std(value, 0)
    }

    /// `mean ± std` with `decimals` (shares, normalised scores).
    #[must_use]
    pub fn decimals_mean_std(value: Option<(f64, f64)>, decimals: usize) -> Self {
        match value {
            Some((m, s)) => Self {
                display: format!("{m:.decimals$} ± {s:.decimals$}"),
                raw: vec![format!("{m:?}"), format!("{s:?}")],
                bold: false,
            },
            None => Self::missing(2),
        }
    }

    /// `value [low, high]` with `decimals`.
    #[must_use]
    pub fn decimals_interval(value: Option<(f64, f64, f64)>, decimals: usize) -> Self {
        match value {
            Some((v, lo, hi)) => Self {
                display: format!("{v:.decimals$} [{lo:.decimals$}, {hi:.decimals$}]"),
                raw: vec![format!("{v:?}"), format!("{lo:?}"), format!("{hi:?}")],
                bold: false,
            },
            None => Self::missing(3),
        }
    }

    /// `iqm [low, high]`, in whole returns.
    #[must_use]
    pub fn interval(value: Option<(f64, f64, f64)>) -> Self {
        Self::decimals_interval(value, 0)
    }

    /// No value (`fields` empty CSV fields).
    #[must_use]
    pub fn missing(fields: usize) -> Self {
        Self { display: "–".into(), raw: vec![String::new(); fields], bold: false }
    }

    #[must_use]
    pub fn bold(self, bold: bool) -> Self {
        Self { bold, ..self }
    }
}

/// A column: its heading, and its CSV field names (one per raw field of its entries).
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnSpec {
    pub heading: String,
    pub fields: Vec<String>,
}

impl ColumnSpec {
    #[must_use]
    pub fn new(heading: &str, fields: &[&str]) -> Self {
        Self { heading: heading.into(), fields: fields.iter().map(|f| (*f).to_owned()).collect() }
    }
}

/// A table with its caption, and the notes that explain how it is computed and read: the
/// caption is what a paper's float carries, so it stays short; the notes follow the table in
/// the report's README.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub caption: String,
    pub notes: String,
    pub columns: Vec<ColumnSpec>,
    pub rows: Vec<Vec<Entry>>,
}

/// The widths a LaTeX float is laid out for, in points: a two-column article's column and
/// text width (10 pt; AAMAS's and NeurIPS's are a little wider, so a table that fits here
/// fits there).
const COLUMN_PT: f64 = 229.0;
const TEXT_PT: f64 = 469.0;
/// The width of a character at 8 pt (half an em: digits are exactly that, letters average
/// a little less; `±`, set in math, counts as two) and a column's padding (`\tabcolsep` on
/// both sides).
const CHAR_PT: f64 = 4.0;
const PADDING_PT: f64 = 12.0;
/// A text column whose longest entry is longer than this wraps in a paragraph column of
/// [`WRAP_SHARE`] of the float's width.
const LATEX_WRAP_CHARS: usize = 32;
const WRAP_SHARE: f64 = 0.22;
/// The share of a float's width its columns are packed to: the character widths above are
/// estimates (capitals are wider), and an overfull table is the failure to avoid.
const FILL: f64 = 0.9;
/// A line of the 8 pt tables and notes (`\fontsize{8}{9.5}`), the caption's lines, and the
/// height a float may take: about 80% of a two-column page's text height, so that a float
/// and its caption never pass the page.
const LINE_PT: f64 = 9.5;
const CAPTION_PT: f64 = 40.0;
const FLOAT_PT: f64 = 520.0;

/// Whether an entry reads as text (left-aligned) rather than as a number (right-aligned).
fn is_text(display: &str) -> bool {
    display.chars().next().is_some_and(char::is_alphabetic)
}

/// `text` escaped for LaTeX: its special characters, and the Unicode our entries use set in
/// math mode where text mode has no glyph (a bare `>` prints as "¿" in OT1).
fn latex_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut previous: Option<char> = None;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        let next_is_digit = chars.peek().is_some_and(char::is_ascii_digit);
        let starts_number = previous.is_none_or(|p| matches!(p, ' ' | '[' | '(' | ',' | '=' | '/'));
        match c {
            '\\' => out.push_str(r"\textbackslash{}"),
            '&' | '%' | '_' | '#' | '$' | '{' | '}' => {
                out.push('\\');
                out.push(c);
            }
            '>' => out.push_str("$>$"),
            '<' => out.push_str("$<$"),
            '|' => out.push_str(r"$|$"),
            '~' => out.push_str(r"\textasciitilde{}"),
            '^' => out.push_str(r"\textasciicircum{}"),
            // A straight double quote: opening after a space or at the start, else closing.
            '"' if previous.is_none_or(|p| p == ' ' || p == '(') => out.push_str("``"),
            '"' | '”' => out.push_str("''"),
            // A hyphen that starts a number is a minus sign.
            '-' if next_is_digit && starts_number => out.push_str("$-$"),
            // `--` (a command-line flag) stays two hyphens, not an en dash.
            '-' if chars.peek() == Some(&'-') => out.push_str("-{}"),
            '±' => out.push_str(r"$\pm$"),
            '–' => out.push_str("--"),
            '—' => out.push_str("---"),
            '…' => out.push_str(r"\ldots{}"),
            'Δ' => out.push_str(r"$\Delta$"),
            '§' => out.push_str(r"\S{}"),
            'α' => out.push_str(r"$\alpha$"),
            'γ' => out.push_str(r"$\gamma$"),
            'τ' => out.push_str(r"$\tau$"),
            'μ' => out.push_str(r"$\mu$"),
            'σ' => out.push_str(r"$\sigma$"),
            'θ' => out.push_str(r"$\theta$"),
            '≥' => out.push_str(r"$\geq$"),
            '≤' => out.push_str(r"$\leq$"),
            '≈' => out.push_str(r"$\approx$"),
            '−' => out.push_str("$-$"),
            '×' => out.push_str(r"$\times$"),
            '·' => out.push_str(r"$\cdot$"),
            '⌊' => out.push_str(r"$\lfloor$"),
            '⌋' => out.push_str(r"$\rfloor$"),
            '√' => out.push_str(r"$\surd$"),
            '→' => out.push_str(r"$\rightarrow$"),
            '“' => out.push_str("``"),
            '’' => out.push('\''),
            other => out.push(other),
        }
        previous = Some(c);
    }
    out
}

impl Table {
    /// Column `i`'s alignment: text columns left, numbers right.
    fn is_text_column(&self, i: usize) -> bool {
        i == 0 || self.rows.iter().any(|row| row.get(i).is_some_and(|e| is_text(&e.display)))
    }

    #[must_use]
    pub fn markdown(&self) -> String {
        let mut text = format!("{}\n\n", self.caption);
        let headings: Vec<&str> = self.columns.iter().map(|c| c.heading.as_str()).collect();
        let _ = writeln!(text, "| {} |", headings.join(" | "));
        let rules: Vec<&str> =
            (0..self.columns.len()).map(|i| if self.is_text_column(i) { "---" } else { "---:" }).collect();
        let _ = writeln!(text, "| {} |", rules.join(" | "));
        for row in &self.rows {
            let cells: Vec<String> = row
                .iter()
                .map(|e| if e.bold { format!("**{}**", e.display) } else { e.display.clone() })
                .collect();
            let _ = writeln!(text, "| {} |", cells.join(" | "));
        }
        if !self.notes.is_empty() {
            let _ = writeln!(text, "\n{}", self.notes);
        }
        text
    }

    pub fn csv(&self) -> Result<String, csv::Error> {
        let mut writer = csv::Writer::from_writer(Vec::new());
        writer.write_record(self.columns.iter().flat_map(|c| c.fields.iter()))?;
        for row in &self.rows {
            writer.write_record(row.iter().flat_map(|e| e.raw.iter()))?;
        }
        let bytes = writer.into_inner().map_err(|e| csv::Error::from(e.into_error()))?;
        String::from_utf8(bytes).map_err(|e| csv::Error::from(std::io::Error::other(e)))
    }

    /// The caption a LaTeX float carries: the document numbers the table itself, so a
    /// leading "Table N: " is dropped, and a label with words after its number ("Table 4
    /// (ablations): ") keeps only the words ("Ablations: "), so that no caption reads
    /// "Table 6: Table 4".
    fn float_caption(&self) -> String {
        let caption = self.unlabelled_caption();
        let mut chars = caption.chars();
        chars.next().map_or_else(String::new, |first| format!("{}{}", first.to_uppercase(), chars.as_str()))
    }

    /// The caption without a leading "Table N" label (see [`Self::float_caption`]).
    fn unlabelled_caption(&self) -> String {
        let Some((head, rest)) = self.caption.split_once(": ") else { return self.caption.clone() };
        let Some(after) = head.strip_prefix("Table ") else { return self.caption.clone() };
        // A label is a short number or letter ("2", "10", "X"), perhaps followed by words.
        let (number, words) = after.split_once(' ').unwrap_or((after, ""));
        if number.is_empty() || number.len() > 3 || number.chars().any(char::is_lowercase) {
            return self.caption.clone();
        }
        // [`Self::float_caption`] capitalises what is left.
        let words = words.trim().trim_start_matches('(').trim_end_matches(')');
        if words.is_empty() { rest.to_owned() } else { format!("{words}: {rest}") }
    }

    /// The longest entry of column `i`, heading included, in characters (see [`CHAR_PT`]).
    fn longest(&self, i: usize) -> usize {
        let width = |text: &str| text.chars().map(|c| if c == '±' { 2 } else { 1 }).sum::<usize>();
        let entries = self.rows.iter().filter_map(|r| r.get(i)).map(|e| width(&e.display));
        entries.chain([width(&self.columns[i].heading)]).max().unwrap_or(0)
    }

    /// Whether column `i` wraps its entries in a paragraph column.
    fn wraps(&self, i: usize) -> bool {
        self.is_text_column(i) && self.longest(i) > LATEX_WRAP_CHARS
    }

    /// Column `i`'s width in points at 8 pt, in a float `float_pt` wide.
    fn width_pt(&self, i: usize, float_pt: f64) -> f64 {
        if self.wraps(i) {
            WRAP_SHARE * float_pt + PADDING_PT
        } else {
            self.longest(i) as f64 * CHAR_PT + PADDING_PT
        }
    }

    /// The columns of each LaTeX part, and whether the table spans the page: the whole table where
    /// it fits a column or the page, else its leading text columns (the rows' names, at most
    /// two) repeated in front of as many of the rest as fit the page.
    fn latex_parts(&self) -> (Vec<Vec<usize>>, bool) {
        let n = self.columns.len();
        let total = |columns: &[usize], float_pt: f64| {
            columns.iter().map(|&i| self.width_pt(i, float_pt)).sum::<f64>()
        };
        let all: Vec<usize> = (0..n).collect();
        if total(&all, COLUMN_PT) <= FILL * COLUMN_PT {
            return (vec![all], false);
        }
        // Column 0 is always a text column, so there is at least one key.
        let keys: Vec<usize> = (0..n).take_while(|&i| self.is_text_column(i)).take(2).collect();
        let mut parts: Vec<Vec<usize>> = Vec::new();
        let mut part = keys.clone();
        for i in keys.len()..n {
            if part.len() > keys.len() && total(&part, TEXT_PT) + self.width_pt(i, TEXT_PT) > FILL * TEXT_PT {
                parts.push(std::mem::replace(&mut part, keys.clone()));
            }
            part.push(i);
        }
        parts.push(part);
        (parts, true)
    }

    #[must_use]
    /// The table as one LaTeX float that compiles in an AAMAS or NeurIPS template: booktabs
    /// rules, at 8 pt whatever the document class (`\fontsize{8}{9.5}`) and never shrunk; a
    /// table wider than a column is set across the page (`table*`), and one wider than the
    /// page in parts, stacked in the same float, that repeat the rows' names. The notes
    /// (what each column means) follow the table in the float, so that none is undefined.
    pub fn latex(&self, label: &str) -> String {
        let (parts, wide) = self.latex_parts();
        let float = if wide { "table*" } else { "table" };
        let (width, width_pt) = if wide { ("\\textwidth", TEXT_PT) } else { ("\\columnwidth", COLUMN_PT) };
        let tabulars: Vec<(String, f64)> =
            parts.iter().map(|columns| self.latex_tabular(columns, width, width_pt)).collect();
        let notes = (!self.notes.is_empty()).then(|| {
            let text = latex_escape(&self.notes.replace(['*', '`'], ""));
            let lines = (self.notes.chars().count() as f64 * CHAR_PT / width_pt).ceil();
            (format!("\\par\\smallskip\n\\parbox{{{width}}}{{\\raggedright {text}}}\n"), lines * LINE_PT)
        });
        // Floats cannot break across pages: parts that would not fit one page go on in
        // further floats, "(continued)", the notes after the last.
        let mut floats: Vec<Vec<String>> = vec![Vec::new()];
        let mut height = CAPTION_PT;
        for (tabular, part_height) in tabulars {
            if !floats.last().is_some_and(Vec::is_empty) && height + part_height > FLOAT_PT {
                floats.push(Vec::new());
                height = CAPTION_PT;
            }
            height += part_height;
            if let Some(current) = floats.last_mut() {
                current.push(tabular);
            }
        }
        if let Some((text, notes_height)) = notes {
            if height + notes_height > FLOAT_PT {
                floats.push(Vec::new());
            }
            if let Some(current) = floats.last_mut() {
                current.push(text);
            }
        }
        let mut text = String::from(
            "% Needs \\usepackage{booktabs} (the rules) and \\usepackage{array} (wrapped columns).\n",
        );
        let caption = latex_escape(&self.float_caption());
        for (k, blocks) in floats.iter().enumerate() {
            let (caption, part_label) = if k == 0 {
                (caption.clone(), label.to_owned())
            } else {
                (format!("{caption} (continued)"), format!("{label}-{}", k + 1))
            };
            let _ = writeln!(
                text,
                "\\begin{{{float}}}[t]\n\\centering\n\\fontsize{{8}}{{9.5}}\\selectfont\n\\caption{{{caption}}}\n\\label{{{part_label}}}"
            );
            for (i, block) in blocks.iter().enumerate() {
                // Parts are spaced apart; the notes carry their own smaller space.
                if i > 0 && !block.starts_with("\\par\\smallskip") {
                    text.push_str("\\par\\medskip\n");
                }
                text.push_str(block);
            }
            let _ = writeln!(text, "\\end{{{float}}}");
        }
        text
    }

    /// One part's tabular over `columns`, and its estimated height in points.
    fn latex_tabular(&self, columns: &[usize], width: &str, width_pt: f64) -> (String, f64) {
        let align: String = columns
            .iter()
            .map(|&i| match (self.wraps(i), self.is_text_column(i)) {
                (true, _) => format!(">{{\\raggedright\\arraybackslash}}p{{{WRAP_SHARE}{width}}}"),
                (false, true) => "l".to_owned(),
                (false, false) => "r".to_owned(),
            })
            .collect();
        let mut text = format!("\\begin{{tabular}}{{{align}}}\n\\toprule\n");
        let headings: Vec<String> = columns.iter().map(|&i| latex_escape(&self.columns[i].heading)).collect();
        let _ = writeln!(text, "{} \\\\\n\\midrule", headings.join(" & "));
        // A wrapped cell takes as many lines as its text needs at its column's width.
        let per_line = (WRAP_SHARE * width_pt / CHAR_PT).max(1.0);
        let mut lines = 3.0;
        for row in &self.rows {
            let cells: Vec<String> = columns
                .iter()
                .filter_map(|&i| row.get(i))
                .map(|e| {
                    if e.bold {
                        format!("\\textbf{{{}}}", latex_escape(&e.display))
                    } else {
                        latex_escape(&e.display)
                    }
                })
                .collect();
            let _ = writeln!(text, "{} \\\\", cells.join(" & "));
            let tallest = columns
                .iter()
                .filter(|&&i| self.wraps(i))
                .filter_map(|&i| row.get(i))
                .map(|e| (e.display.chars().count() as f64 / per_line).ceil())
                .fold(1.0, f64::max);
            lines += tallest;
        }
        text.push_str("\\bottomrule\n\\end{tabular}\n");
        (text, lines * LINE_PT)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        Table {
            caption: "Table X: returns & more".into(),
            notes: String::new(),
            columns: vec![ColumnSpec::new("task", &["task"]), ColumnSpec::new("return", &["mean", "std"])],
            rows: vec![
                vec![Entry::text("hopper"), Entry::mean_std(Some((3741.4, 125.0))).bold(true)],
                vec![Entry::text("ant"), Entry::mean_std(None)],
            ],
        }
    }

    #[test]
    fn a_table_renders_as_markdown_csv_and_latex() {
        let t = table();
        assert_eq!(
            t.markdown(),
            "Table X: returns & more\n\n| task | return |\n| --- | ---: |\n| hopper | **3741 ± 125** |\n| ant | – |\n"
        );
        assert_eq!(t.csv().unwrap(), "task,mean,std\nhopper,3741.4,125.0\nant,,\n");
        let latex = t.latex("tab:x");
        assert!(
            latex.contains("\\caption{Returns \\& more}\n\\label{tab:x}"),
            "the float numbers itself: {latex}"
        );
        assert!(
            latex.contains("\\begin{table}[t]")
                && latex.contains("\\fontsize{8}{9.5}")
                && !latex.contains("resizebox"),
            "two columns fit a column at 8 pt, never shrunk: {latex}"
        );
        assert!(latex.contains("\\begin{tabular}{lr}"), "text left, numbers right: {latex}");
        assert!(latex.contains("hopper & \\textbf{3741 $\\pm$ 125} \\\\"), "{latex}");
        assert!(latex.contains("ant & -- \\\\"), "{latex}");
        assert!(t.markdown().contains("| --- | ---: |"));
    }

    #[test]
    fn latex_sets_comparisons_and_minus_signs_in_math_and_keeps_hyphens() {
        assert_eq!(latex_escape("P(X > Y)"), "P(X $>$ Y)");
        assert_eq!(latex_escape("-137 [-633, 359]"), "$-$137 [$-$633, 359]");
        assert_eq!(
            latex_escape("td3-repo2019 c2hrl-gc"),
            "td3-repo2019 c2hrl-gc",
            "a hyphen in a name stays"
        );
        assert_eq!(latex_escape("ours − ref."), "ours $-$ ref.");
        assert_eq!(latex_escape("(--allow-stale)"), "(-{}-allow-stale)", "a flag, not an en dash");
        assert_eq!(latex_escape("[-5,-3]"), "[$-$5,$-$3]");
        assert_eq!(latex_escape("50% & a_b"), "50\\% \\& a\\_b");
        assert_eq!(latex_escape("\"detectable\" is “x”"), "``detectable'' is ``x''");
    }

    #[test]
    fn a_wide_table_spans_the_page_and_a_wider_one_is_split_repeating_its_names() {
        // Two name columns (32 pt each) and nine of 92 pt (a 20-character heading): three of
        // those fit beside the names in 90% of a 469 pt page, so three parts.
        let table = |numbers: usize| {
            let columns: Vec<ColumnSpec> = (0..2 + numbers)
                .map(|i| {
                    if i < 2 {
                        ColumnSpec::new(&format!("name{i}"), &["x"])
                    } else {
                        ColumnSpec::new(&format!("a long heading {i:>5}"), &["x"])
                    }
                })
                .collect();
            let row: Vec<Entry> = (0..2 + numbers)
                .map(
                    |i| if i < 2 { Entry::text(format!("row{i}")) } else { Entry::number(Some(i as f64), 0) },
                )
                .collect();
            Table { caption: "Table 2: wide".into(), notes: String::new(), columns, rows: vec![row] }
        };
        let page = table(3).latex("tab:p");
        assert_eq!(
            (page.matches("\\begin{table*}").count(), page.matches("\\begin{table}").count()),
            (1, 0),
            "{page}"
        );
        let latex = table(9).latex("tab:w");
        assert_eq!(table(9).latex_parts().0.len(), 3);
        assert_eq!(
            (latex.matches("\\begin{table*}").count(), latex.matches("\\caption").count()),
            (1, 1),
            "one float: {latex}"
        );
        assert_eq!(latex.matches("\\begin{tabular}").count(), 3, "{latex}");
        assert_eq!(latex.matches("name0 & name1").count(), 3, "each part names its rows");
        assert!(!latex.contains("Table 2"), "the document numbers its floats");
        let ablations = Table { caption: "Table 4 (ablations): returns".into(), ..table(1) };
        assert_eq!(ablations.float_caption(), "Ablations: returns");
        let lower = Table { caption: "Table 1: max average return".into(), ..table(1) };
        assert_eq!(lower.float_caption(), "Max average return", "a caption starts with a capital");
        let plain = Table { caption: "Tables: none".into(), ..table(1) };
        assert_eq!(plain.float_caption(), "Tables: none", "not a table label");
    }
}
