//! A report table and its three renderings: Markdown (README, GitHub), CSV (other tools: raw
//! numbers at full precision) and LaTeX (papers; booktabs).

use std::fmt::Write as _;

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

/// A table with its caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub caption: String,
    pub columns: Vec<ColumnSpec>,
    pub rows: Vec<Vec<Entry>>,
}

impl Table {
    #[must_use]
    pub fn markdown(&self) -> String {
        let mut text = format!("{}\n\n", self.caption);
        let headings: Vec<&str> = self.columns.iter().map(|c| c.heading.as_str()).collect();
        let _ = writeln!(text, "| {} |", headings.join(" | "));
        let rules: Vec<&str> = (0..self.columns.len()).map(|i| if i == 0 { "---" } else { "---:" }).collect();
        let _ = writeln!(text, "| {} |", rules.join(" | "));
        for row in &self.rows {
            let cells: Vec<String> = row
                .iter()
                .map(|e| if e.bold { format!("**{}**", e.display) } else { e.display.clone() })
                .collect();
            let _ = writeln!(text, "| {} |", cells.join(" | "));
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

    #[must_use]
    /// The table as a LaTeX `table` float that compiles in an AAMAS or NeurIPS template:
    /// booktabs rules, scaled to the column width, labelled `label` for `\ref`. The document
    /// numbers the table itself, so the caption drops a leading "Table N: ".
    pub fn latex(&self, label: &str) -> String {
        let escape = |s: &str| {
            s.replace('\\', r"\textbackslash{}")
                .replace('&', r"\&")
                .replace('%', r"\%")
                .replace('_', r"\_")
                .replace('#', r"\#")
                .replace('±', r"$\pm$")
                .replace('–', "--")
                .replace('Δ', r"$\Delta$")
                .replace('§', r"\S{}")
                .replace('α', r"$\alpha$")
                .replace('γ', r"$\gamma$")
                .replace('τ', r"$\tau$")
                .replace('μ', r"$\mu$")
                .replace('≥', r"$\geq$")
                .replace('≤', r"$\leq$")
                .replace('−', r"$-$")
                .replace('×', r"$\times$")
                .replace('·', r"$\cdot$")
                .replace('⌊', r"$\lfloor$")
                .replace('⌋', r"$\rfloor$")
        };
        let caption = match self.caption.split_once(": ") {
            Some((head, rest)) if head.starts_with("Table ") && head.len() <= "Table 10".len() => rest,
            _ => self.caption.as_str(),
        };
        let mut text = String::from(
            "% Needs \\usepackage{booktabs} (the rules) and \\usepackage{graphicx} (\\resizebox).\n\
             \\begin{table}[t]\n\\centering\n",
        );
        let _ = writeln!(text, "\\caption{{{}}}\n\\label{{{label}}}", escape(caption));
        // Nine columns do not fit a two-column page's column: scale the whole tabular to it.
        text.push_str("\\resizebox{\\columnwidth}{!}{%\n");
        let align: String = (0..self.columns.len()).map(|i| if i == 0 { 'l' } else { 'r' }).collect();
        let _ = writeln!(text, "\\begin{{tabular}}{{{align}}}\n\\toprule");
        let headings: Vec<String> = self.columns.iter().map(|c| escape(&c.heading)).collect();
        let _ = writeln!(text, "{} \\\\\n\\midrule", headings.join(" & "));
        for row in &self.rows {
            let cells: Vec<String> =
                row.iter()
                    .map(|e| {
                        if e.bold {
                            format!("\\textbf{{{}}}", escape(&e.display))
                        } else {
                            escape(&e.display)
                        }
                    })
                    .collect();
            let _ = writeln!(text, "{} \\\\", cells.join(" & "));
        }
        text.push_str("\\bottomrule\n\\end{tabular}}\n\\end{table}\n");
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        Table {
            caption: "Table X: returns & more".into(),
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
            latex.contains("\\caption{returns \\& more}\n\\label{tab:x}"),
            "the float numbers itself: {latex}"
        );
        assert!(
            latex.contains("\\resizebox{\\columnwidth}{!}{%") && latex.contains("\\end{tabular}}"),
            "{latex}"
        );
        assert!(latex.contains("hopper & \\textbf{3741 $\\pm$ 125} \\\\"), "{latex}");
        assert!(latex.contains("ant & -- \\\\"), "{latex}");
    }
}
