//! A self-contained HTML report: headings, paragraphs, tables, legends and figures, the PNGs
//! embedded as base64 `data:` URIs so the one file can be mailed or opened anywhere.

use base64::Engine;

use super::Figure;

/// One piece of a report, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A section heading.
    Heading(String),
    /// A paragraph of text.
    Paragraph(String),
    /// A figure with its caption (title, axes, units: the figure itself holds only numbers).
    Figure {
        /// The figure.
        figure: Figure,
        /// Its caption.
        caption: String,
    },
    /// Coloured swatches with names: the legend of the line charts that follow.
    Legend(Vec<(String, [u8; 3])>),
    /// A table.
    Table {
        /// Column headings.
        header: Vec<String>,
        /// Rows of cells, in column order.
        rows: Vec<Vec<String>>,
    },
}

/// Escape text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// The PNG as a `data:image/png;base64,…` URI.
pub fn data_uri(f: &Figure) -> String {
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&f.png)
    )
}

/// A whole HTML page.
pub fn html_page(title: &str, blocks: &[Block]) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{}</title>\n", escape(title)));
    h.push_str(
        "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}\
table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:.2em .6em;text-align:right}\
th{background:#f2f2f2}figure{margin:1.5em 0}figcaption{color:#333;font-size:.9em}\
.sw{display:inline-block;width:1em;height:1em;vertical-align:middle;margin:0 .3em 0 1em}</style>\n",
    );
    h.push_str("</head>\n<body>\n");
    h.push_str(&format!("<h1>{}</h1>\n", escape(title)));
    for b in blocks {
        match b {
            Block::Heading(t) => h.push_str(&format!("<h2>{}</h2>\n", escape(t))),
            Block::Paragraph(t) => h.push_str(&format!("<p>{}</p>\n", escape(t))),
            Block::Figure { figure, caption } => h.push_str(&format!(
                "<figure><img src=\"{}\" width=\"{}\" height=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
                data_uri(figure),
                figure.width,
                figure.height,
                escape(caption),
                escape(caption)
            )),
            Block::Legend(items) => {
                h.push_str("<p>");
                for (name, c) in items {
                    h.push_str(&format!(
                        "<span class=\"sw\" style=\"background:#{:02x}{:02x}{:02x}\"></span>{}",
                        c[0],
                        c[1],
                        c[2],
                        escape(name)
                    ));
                }
                h.push_str("</p>\n");
            }
            Block::Table { header, rows } => {
                h.push_str("<table>\n<tr>");
                for c in header {
                    h.push_str(&format!("<th>{}</th>", escape(c)));
                }
                h.push_str("</tr>\n");
                for r in rows {
                    h.push_str("<tr>");
                    for c in r {
                        h.push_str(&format!("<td>{}</td>", escape(c)));
                    }
                    h.push_str("</tr>\n");
                }
                h.push_str("</table>\n");
            }
        }
    }
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_figures_embedded() {
        let f = Figure {
            png: vec![0x89, b'P', b'N', b'G'],
            width: 3,
            height: 2,
            range: (0.0, 1.0),
        };
        let page = html_page(
            "a <b> & c",
            &[
                Block::Paragraph("x < y".into()),
                Block::Figure {
                    figure: f,
                    caption: "\"cap\"".into(),
                },
            ],
        );
        assert!(page.contains("<title>a &lt;b&gt; &amp; c</title>"));
        assert!(page.contains("<p>x &lt; y</p>"));
        assert!(page.contains("src=\"data:image/png;base64,iVBORw==\""));
        assert!(page.contains("&quot;cap&quot;"));
        assert!(!page.contains("src=\"http"));
    }
}
