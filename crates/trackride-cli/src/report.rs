//! Self-contained HTML run reports.
//!
//! The file carries its CSS and its figures inline, with no scripts and no
//! external links, so it can be mailed or archived alone and still shows
//! everything.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use serde_json::Value;

/// A self-contained HTML report: title, a summary table, then figures
/// inlined (the SVG text embedded, so the file works when moved alone).
#[derive(Debug, Clone)]
pub struct Report {
    title: String,
    /// Finished HTML fragments, in document order.
    body: Vec<Fragment>,
    figures: usize,
}

/// A part of a report's body.
#[derive(Debug, Clone)]
enum Fragment {
    /// Finished HTML.
    Html(String),
    /// A figure's SVG document as read, and where its `<svg>` element lies in it: kept
    /// whole, not copied into the page (the default run's four are 300 kB).
    Svg(String, std::ops::Range<usize>),
}

impl Fragment {
    fn text(&self) -> &str {
        match self {
            Fragment::Html(html) => html,
            Fragment::Svg(document, svg) => &document[svg.clone()],
        }
    }
}

const CSS: &str = "\
body{margin:0;background:#fff;color:#1e1e1e;\
font:16px/1.5 system-ui,-apple-system,'Segoe UI',Roboto,'Helvetica Neue',Arial,sans-serif}\
main{max-width:1000px;margin:0 auto;padding:24px 28px 48px}\
h1{font-size:1.8em;margin:0.4em 0 0.6em;border-bottom:2px solid #1f77b4;padding-bottom:0.2em}\
h2{font-size:1.25em;margin:1.6em 0 0.5em}\
p{margin:0.6em 0}\
table{border-collapse:collapse;margin:0.5em 0 1em;font-size:0.95em}\
th,td{border:1px solid #d0d0d0;padding:4px 10px;text-align:left;vertical-align:top}\
th{background:#f3f5f7;font-weight:600}\
tbody tr:nth-child(even){background:#fafafa}\
td.num{text-align:right;font-variant-numeric:tabular-nums}\
td.key{font-family:ui-monospace,'DejaVu Sans Mono',Menlo,Consolas,monospace;font-size:0.92em}\
figure{margin:1.5em 0;padding:0}\
figure svg{display:block;max-width:100%;height:auto;margin:0 auto}\
figcaption{font-size:0.95em;color:#444;margin-top:0.4em;text-align:center}\
";

impl Report {
    /// An empty report with this title (also the page title).
    pub fn new(title: &str) -> Self {
        Report {
            title: title.to_owned(),
            body: Vec::new(),
            figures: 0,
        }
    }

    /// A paragraph of plain text (HTML-escaped).
    pub fn paragraph(&mut self, text: &str) -> &mut Self {
        self.body
            .push(Fragment::Html(format!("<p>{}</p>\n", escape(text))));
        self
    }

    /// A key/value table from a JSON object: nested objects flattened to
    /// dotted keys, arrays of numbers shown as comma lists, numbers formatted
    /// with 4 significant digits (integers are shown exactly: they are
    /// counts and seeds, where rounding would mislead).
    pub fn json_table(&mut self, heading: &str, value: &Value) -> &mut Self {
        let mut rows = Vec::new();
        flatten_json("", value, &mut rows);
        let mut html = section_heading(heading);
        html.push_str("<table>\n<thead><tr><th>key</th><th>value</th></tr></thead>\n<tbody>\n");
        for (key, val, numeric) in rows {
            let class = if numeric { " class=\"num\"" } else { "" };
            let _ = writeln!(
                html,
                "<tr><td class=\"key\">{}</td><td{class}>{}</td></tr>",
                escape(&key),
                escape(&val)
            );
        }
        html.push_str("</tbody>\n</table>\n");
        self.body.push(Fragment::Html(html));
        self
    }

    /// A table with header and rows of strings (HTML-escaped).
    pub fn table(&mut self, heading: &str, header: &[&str], rows: &[Vec<String>]) -> &mut Self {
        let mut html = section_heading(heading);
        html.push_str("<table>\n");
        if !header.is_empty() {
            html.push_str("<thead><tr>");
            for h in header {
                let _ = write!(html, "<th>{}</th>", escape(h));
            }
            html.push_str("</tr></thead>\n");
        }
        html.push_str("<tbody>\n");
        for row in rows {
            html.push_str("<tr>");
            for cell in row {
                // Right-aligned numbers line up their digits down a column.
                let class = if looks_numeric(cell) { " class=\"num\"" } else { "" };
                let _ = write!(html, "<td{class}>{}</td>", escape(cell));
            }
            html.push_str("</tr>\n");
        }
        html.push_str("</tbody>\n</table>\n");
        self.body.push(Fragment::Html(html));
        self
    }

    /// Embeds an SVG file (read from disk) with a caption.
    pub fn figure(&mut self, svg_path: &Path, caption: &str) -> Result<&mut Self> {
        let text = std::fs::read_to_string(svg_path)
            .with_context(|| format!("cannot read figure {}", svg_path.display()))?;
        let svg = inline_svg(&text).with_context(|| format!("cannot embed figure {}", svg_path.display()))?;
        self.figures += 1;
        self.body.push(Fragment::Html("<figure>\n".to_owned()));
        self.body.push(Fragment::Svg(text, svg));
        self.body.push(Fragment::Html(format!(
            "\n<figcaption>Figure {}: {}</figcaption>\n</figure>\n",
            self.figures,
            escape(caption)
        )));
        Ok(self)
    }

    /// Writes the document to `out`, each part with the characters that markup does not
    /// allow replaced ([`legal_markup`]): the figures come from files, and whatever escaped
    /// their writer is replaced here. Part by part, the page is never one string.
    fn write_to(&self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        let title = escape(&self.title);
        write!(
            out,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{title}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<main>\n<h1>{title}</h1>\n"
        )?;
        for part in &self.body {
            out.write_all(legal_markup(part.text()).as_bytes())?;
        }
        out.write_all(b"</main>\n</body>\n</html>\n")
    }

    /// The whole document as one HTML string.
    #[cfg(test)]
    pub fn to_html(&self) -> String {
        let mut html = Vec::new();
        self.write_to(&mut html).expect("writing to memory");
        String::from_utf8(html).expect("the parts are text")
    }

    /// Writes the report to `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let written = std::fs::File::create(path).and_then(|file| {
            let mut out = std::io::BufWriter::with_capacity(1 << 16, file);
            self.write_to(&mut out)?;
            std::io::Write::flush(&mut out)
        });
        written.with_context(|| format!("cannot write report {}", path.display()))
    }
}

fn section_heading(heading: &str) -> String {
    if heading.is_empty() {
        String::new()
    } else {
        format!("<h2>{}</h2>\n", escape(heading))
    }
}

/// Escapes text for element content and for quoted attribute values alike.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c if !markup_char(c) => out.push('\u{fffd}'),
            _ => out.push(c),
        }
    }
    out
}

/// False for the characters that XML 1.0 does not allow (C0 controls but tab, LF and CR;
/// U+FFFE and U+FFFF) and that HTML reads as errors (DEL, the C1 controls): an SVG with
/// one does not parse, and a report shows garbage. Such a character in a vehicle's name
/// is replaced by U+FFFD wherever the name is written as markup.
pub fn markup_char(c: char) -> bool {
    !matches!(c, '\u{0}'..='\u{8}' | '\u{b}' | '\u{c}' | '\u{e}'..='\u{1f}' | '\u{7f}'..='\u{9f}' | '\u{fffe}' | '\u{ffff}')
}

/// `text` with every character that [`markup_char`] refuses replaced by U+FFFD.
pub fn legal_markup(text: &str) -> std::borrow::Cow<'_, str> {
    if legal_bytes(text.as_bytes()) {
        std::borrow::Cow::Borrowed(text)
    } else {
        text.chars()
            .map(|c| if markup_char(c) { c } else { '\u{fffd}' })
            .collect::<String>()
            .into()
    }
}

/// Whether the UTF-8 `bytes` hold only characters that [`markup_char`] allows. The
/// refused characters are single bytes (the C0 controls but tab, LF and CR; DEL),
/// `C2 80`…`C2 9F` (the C1 controls) and `EF BF BE`/`EF BF BF`, so bytes are read, not
/// characters: decoding every character cost 12 M instructions of the default run (its
/// reports and figures carry `²`, `·` and `–`). Most of a report or figure is printable
/// ASCII, which is checked a chunk at a time without branches (vectorised); only a chunk
/// with another byte is read byte by byte.
fn legal_bytes(bytes: &[u8]) -> bool {
    const CHUNK: usize = 64;
    let printable = |b: u8| (b' '..=b'~').contains(&b) | (b == b'\t') | (b == b'\n') | (b == b'\r');
    let mut start = 0;
    while start < bytes.len() {
        let end = (start + CHUNK).min(bytes.len());
        // A sequence that the byte-wise check refuses starts with a byte that is not
        // printable, so an all-printable chunk starts none.
        let all_printable = bytes[start..end].iter().fold(true, |all, &b| all & printable(b));
        if !all_printable && !legal_bytes_from(bytes, start..end) {
            return false;
        }
        start = end;
    }
    true
}

/// [`legal_bytes`] for the sequences that start in `starts`, read a byte at a time
/// (a sequence may end beyond it).
fn legal_bytes_from(bytes: &[u8], starts: std::ops::Range<usize>) -> bool {
    for i in starts {
        match bytes[i] {
            b' '..=b'~' | b'\t' | b'\n' | b'\r' => {}
            0xC2 if matches!(bytes.get(i + 1), Some(0x80..=0x9F)) => return false,
            0xEF if bytes.get(i + 1) == Some(&0xBF) && matches!(bytes.get(i + 2), Some(0xBE | 0xBF)) => {
                return false
            }
            0x80..=0xFF => {}
            _ => return false,
        }
    }
    true
}

/// Where the `<svg>` element of an SVG document lies in it, ready to sit inside HTML:
/// an XML declaration or doctype is not allowed there.
fn inline_svg(text: &str) -> Result<std::ops::Range<usize>> {
    let Some(start) = text.find("<svg") else {
        bail!("not an SVG document (no <svg> element)");
    };
    let Some(end) = text.rfind("</svg>") else {
        bail!("SVG document is truncated (no closing </svg>)");
    };
    if end < start {
        bail!("SVG document is malformed");
    }
    let range = start..end + "</svg>".len();
    let svg = &text[range.clone()];
    // The report promises no scripts; an SVG carrying one would break that.
    // Looked for at each tag, in any case, without a lowercase copy of the figure.
    let script = svg.match_indices('<').any(|(at, _)| {
        svg.as_bytes()
            .get(at..at + 7)
            .is_some_and(|tag| tag.eq_ignore_ascii_case(b"<script"))
    });
    if script {
        bail!("SVG contains a script, which the report does not allow");
    }
    Ok(range)
}

/// Rows of (dotted key, shown value, is numeric).
fn flatten_json(prefix: &str, value: &Value, rows: &mut Vec<(String, String, bool)>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_owned()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match value {
        Value::Object(map) if !map.is_empty() => {
            for (k, v) in map {
                flatten_json(&key(k), v, rows);
            }
        }
        Value::Object(_) => rows.push((name_or_value(prefix), "{}".to_owned(), false)),
        Value::Array(items) if !items.is_empty() && items.iter().all(Value::is_number) => {
            let list: Vec<String> = items.iter().map(format_json_number).collect();
            rows.push((name_or_value(prefix), list.join(", "), true));
        }
        Value::Array(items) if items.is_empty() => rows.push((name_or_value(prefix), "[]".to_owned(), false)),
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                flatten_json(&format!("{}[{i}]", name_or_value(prefix)), v, rows);
            }
        }
        Value::Number(_) => rows.push((name_or_value(prefix), format_json_number(value), true)),
        Value::String(s) => rows.push((name_or_value(prefix), s.clone(), false)),
        Value::Bool(b) => rows.push((name_or_value(prefix), b.to_string(), false)),
        Value::Null => rows.push((name_or_value(prefix), "null".to_owned(), false)),
    }
}

fn name_or_value(prefix: &str) -> String {
    if prefix.is_empty() {
        "value".to_owned()
    } else {
        prefix.to_owned()
    }
}

fn format_json_number(value: &Value) -> String {
    match value {
        Value::Number(n) if n.is_i64() || n.is_u64() => n.to_string(),
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), sig4),
        other => other.to_string(),
    }
}

/// 4 significant digits, trailing zeros dropped. Unlike C's `%.4g`, plain
/// notation is kept up to 999999 because masses, stiffnesses and inertias of
/// a vehicle (13600 kg, 150000 N/m) read better that way.
fn sig4(v: f64) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    if !v.is_finite() {
        return v.to_string();
    }
    // Formatting in exponent form first gives the exponent after rounding,
    // which decides the decimals (999.97 must become "1000", not "1000.0").
    let sci = format!("{v:.3e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if (4..6).contains(&exp) {
        // Digits beyond the fourth are rounded away, not printed.
        let rounded = mantissa.parse::<f64>().unwrap_or(v) * 10f64.powi(exp);
        format!("{rounded:.0}")
    } else if (-4..4).contains(&exp) {
        let decimals = (3 - exp) as usize;
        trim_zeros(&format!("{v:.decimals$}")).to_owned()
    } else {
        format!("{}e{exp}", trim_zeros(mantissa))
    }
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

fn looks_numeric(cell: &str) -> bool {
    let t = cell.trim();
    !t.is_empty() && t.parse::<f64>().is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// The byte-wise test refuses exactly the characters `markup_char` refuses, each alone
    /// and between others.
    #[test]
    fn bytes_are_legal_exactly_when_their_characters_are() {
        for c in (0..=0x10FFFFu32).filter_map(char::from_u32) {
            let text = format!("a{c}b");
            assert_eq!(
                legal_bytes(c.to_string().as_bytes()),
                markup_char(c),
                "U+{:04X}",
                c as u32
            );
            assert_eq!(legal_bytes(text.as_bytes()), markup_char(c), "U+{:04X}", c as u32);
        }
        assert_eq!(legal_markup("m/s² – \u{85}"), "m/s² – \u{fffd}");
        // At every place in and across the chunks checked at once.
        let refused = [
            '\u{0}', '\u{1f}', '\u{7f}', '\u{80}', '\u{9f}', '\u{fffe}', '\u{ffff}',
        ];
        let allowed = ['\t', '²', '\u{a0}', '\u{fffd}', '\u{ffbf}', '\u{10ffff}'];
        for at in 0..200 {
            for c in refused.iter().chain(&allowed) {
                let text = format!("{}{c}{}", "x".repeat(at), "y".repeat(200 - at));
                assert_eq!(
                    legal_bytes(text.as_bytes()),
                    markup_char(*c),
                    "U+{:04X} at {at}",
                    *c as u32
                );
            }
        }
    }

    #[test]
    fn escapes_markup() {
        assert_eq!(
            escape("a<b & c>d \"q\" 'x'"),
            "a&lt;b &amp; c&gt;d &quot;q&quot; &#39;x&#39;"
        );
        let mut r = Report::new("T <&>");
        r.paragraph("x < y && y > z")
            .table("rows <h>", &["<col>"], &[vec!["<td>&".to_owned()]]);
        let html = r.to_html();
        assert!(html.contains("<title>T &lt;&amp;&gt;</title>"));
        assert!(html.contains("<p>x &lt; y &amp;&amp; y &gt; z</p>"));
        assert!(html.contains("<th>&lt;col&gt;</th>"));
        assert!(html.contains("&lt;td&gt;&amp;"));
        assert!(!html.contains("<col>") && !html.contains("<td><td>"));
    }

    #[test]
    fn flattens_nested_json() {
        let v = json!({
            "vehicle": {"mass": 13600.0, "wheels": {"count": 6, "k": [1.5e5, 2.25e5]}},
            "speed": 8.333333,
            "name": "BMP-1",
            "tiny": 0.000012345,
            "seed": 1234567,
            "runs": [{"v": 1.0}, "x"],
            "empty": {}
        });
        let mut rows = Vec::new();
        flatten_json("", &v, &mut rows);
        let get = |k: &str| rows.iter().find(|r| r.0 == k).map(|r| r.1.as_str());
        assert_eq!(get("vehicle.mass"), Some("13600"));
        assert_eq!(get("vehicle.wheels.count"), Some("6"));
        assert_eq!(get("vehicle.wheels.k"), Some("150000, 225000"));
        assert_eq!(get("speed"), Some("8.333"));
        assert_eq!(get("name"), Some("BMP-1"));
        assert_eq!(get("tiny"), Some("1.234e-5"));
        assert_eq!(get("seed"), Some("1234567"));
        assert_eq!(get("runs[0].v"), Some("1"));
        assert_eq!(get("runs[1]"), Some("x"));
        assert_eq!(get("empty"), Some("{}"));
        assert_eq!(get("vehicle"), None);
    }

    #[test]
    fn four_significant_digits() {
        assert_eq!(sig4(2.71234), "2.712");
        assert_eq!(sig4(0.5), "0.5");
        assert_eq!(sig4(-1234.56), "-1235");
        assert_eq!(sig4(9999.7), "10000");
        assert_eq!(sig4(123456.0), "123500");
        assert_eq!(sig4(1234567.0), "1.235e6");
        assert_eq!(sig4(0.00012345), "0.0001234");
        assert_eq!(sig4(-2.5e-7), "-2.5e-7");
        assert_eq!(sig4(0.001234), "0.001234");
        assert_eq!(sig4(2.0), "2");
    }

    #[test]
    fn figure_is_inlined_and_checked() {
        let dir = std::env::temp_dir().join(format!("trackride-report-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let svg = dir.join("f.svg");
        std::fs::write(
            &svg,
            "<?xml version=\"1.0\"?>\n<svg viewBox=\"0 0 1 1\"><text>hi</text></svg>\n",
        )
        .unwrap();
        let mut r = Report::new("r");
        r.figure(&svg, "a & b").unwrap();
        let out = dir.join("r.html");
        r.write(&out).unwrap();
        let html = std::fs::read_to_string(&out).unwrap();
        assert!(html.contains("<svg viewBox=\"0 0 1 1\"><text>hi</text></svg>"));
        assert!(!html.contains("<?xml"));
        assert!(html.contains("Figure 1: a &amp; b"));
        // A character that markup refuses, from the figure's file, is replaced in the page.
        std::fs::write(&svg, "<svg><text>a\u{1}b</text></svg>").unwrap();
        let mut r2 = Report::new("r2");
        r2.paragraph("before").figure(&svg, "c").unwrap();
        r2.write(&out).unwrap();
        let html = std::fs::read_to_string(&out).unwrap();
        assert!(html.contains("<text>a\u{fffd}b</text>") && !html.contains('\u{1}'));
        assert_eq!(html, r2.to_html().replace('\u{1}', "\u{fffd}"));

        let err = r.figure(&dir.join("missing.svg"), "m").unwrap_err();
        assert!(format!("{err:#}").contains("missing.svg"));
        std::fs::write(&svg, "<svg><script>alert(1)</script></svg>").unwrap();
        assert!(r.figure(&svg, "s").is_err());
        // In any case, at the very end, and not a word that only starts like it.
        std::fs::write(&svg, "<svg><g/><ScRiPt>x</ScRiPt></svg>").unwrap();
        assert!(r.figure(&svg, "s").is_err());
        std::fs::write(&svg, "<svg><text>scripts</text><scrip/></svg>").unwrap();
        assert!(r.figure(&svg, "s").is_ok());
    }
}
