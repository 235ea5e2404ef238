//! `report.html`: one self-contained page beside a run's, a sweep's or a design's outputs, for a
//! reader who opens the folder in a browser. Everything it shows is inside the file: the video
//! and the images as `data:` URIs, the figures (the SVGs the run wrote) likewise, the tables as
//! HTML, no script, no font, no stylesheet from anywhere else, so it opens the same with no
//! network, mailed or archived.
//!
//! A page is built from the folder as it was written ([`Page::from_dir`]: its videos, its SVG
//! figures, a link to its `.glb`) and the blocks its maker adds (the run's report table, the
//! sweep's rows, the design's `report.md`), then written atomically ([`Page::write`]).

use std::fmt::Write as _;
use std::path::Path;

use base64::Engine as _;

use crate::error::{Error, Result};

use super::write_atomic;

/// The page's name in the folder.
pub const REPORT: &str = "report.html";

/// The most rows of a CSV shown as a table; the rest are counted, not shown.
pub const MAX_TABLE_ROWS: usize = 400;

/// One part of the page, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A section heading.
    Heading(String),
    /// Preformatted text (a report table as the CLI prints it).
    Pre(String),
    /// Markdown, rendered to HTML (a design's `report.md`); raw HTML in it is escaped.
    Markdown(String),
    /// A CSV file's text as a table, at most [`MAX_TABLE_ROWS`] rows.
    Csv {
        /// The file's name, for the caption.
        name: String,
        /// Its text.
        text: String,
    },
    /// An animated GIF or an MP4 of the folder.
    Video {
        /// The file's name.
        name: String,
        /// `image/gif` or `video/mp4`.
        mime: &'static str,
        /// Its bytes.
        bytes: Vec<u8>,
    },
    /// An SVG figure of the folder.
    Figure {
        /// The file's name.
        name: String,
        /// Its bytes.
        svg: Vec<u8>,
    },
    /// A file of the folder the page links to (relative, beside it) without embedding it.
    Link {
        /// The file's name.
        name: String,
        /// What it is.
        what: String,
    },
}

/// A page: its title, the command that made the folder, and its blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct Page {
    /// The title (`jetflex run quadruped`).
    pub title: String,
    /// The command line that made the folder, as typed.
    pub command: String,
    /// What it shows, in order.
    pub blocks: Vec<Block>,
}

impl Page {
    /// A page for `dir` as written: `before` first, then every GIF and MP4 at its top level
    /// (a run's video), every SVG figure there (sorted by name), a link to each `.glb`, then
    /// `after`.
    ///
    /// # Errors
    ///
    /// [`Error::Io`] when the folder or one of its files cannot be read.
    pub fn from_dir(
        dir: &Path,
        title: &str,
        command: &str,
        before: Vec<Block>,
        after: Vec<Block>,
    ) -> Result<Page> {
        let io = |path: &Path, action: &'static str| {
            let path = path.to_path_buf();
            move |source| Error::Io {
                path,
                action,
                source,
            }
        };
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .map_err(io(dir, "cannot list the folder for report.html"))?
            .filter_map(|e| e.ok())
            .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
            .filter_map(|e| e.file_name().into_string().ok())
            .collect();
        names.sort();
        let mut blocks = before;
        let read = |name: &str| {
            let p = dir.join(name);
            std::fs::read(&p).map_err(io(&p, "cannot read for report.html"))
        };
        for (ext, mime) in [("gif", "image/gif"), ("mp4", "video/mp4")] {
            for name in names.iter().filter(|n| n.ends_with(&format!(".{ext}"))) {
                blocks.push(Block::Video {
                    name: name.clone(),
                    mime,
                    bytes: read(name)?,
                });
            }
        }
        let figures: Vec<&String> = names.iter().filter(|n| n.ends_with(".svg")).collect();
        if !figures.is_empty() {
            blocks.push(Block::Heading("Figures".into()));
        }
        for name in figures {
            blocks.push(Block::Figure {
                name: name.clone(),
                svg: read(name)?,
            });
        }
        for name in names.iter().filter(|n| n.ends_with(".glb")) {
            blocks.push(Block::Link {
                name: name.clone(),
                what: "the run as a glTF 2.0 file (Blender, three.js)".into(),
            });
        }
        blocks.extend(after);
        Ok(Page {
            title: title.into(),
            command: command.into(),
            blocks,
        })
    }

    /// The page as HTML.
    pub fn html(&self) -> String {
        let mut h = String::new();
        let b64 = |bytes: &[u8]| base64::engine::general_purpose::STANDARD.encode(bytes);
        let _ = write!(
            h,
            "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta name=\"generator\" content=\"jetflex {}\">\n<title>{}</title>\n<style>{STYLE}</style>\n\
             </head><body>\n<h1>{}</h1>\n<p class=\"command\">Made by <code>{}</code></p>\n",
            env!("CARGO_PKG_VERSION"),
            escape(&self.title),
            escape(&self.title),
            escape(&self.command),
        );
        for block in &self.blocks {
            match block {
                Block::Heading(t) => {
                    let _ = writeln!(h, "<h2>{}</h2>", escape(t));
                }
                Block::Pre(t) => {
                    let _ = writeln!(h, "<pre>{}</pre>", escape(t));
                }
                Block::Markdown(md) => {
                    let events =
                        pulldown_cmark::Parser::new_ext(md, pulldown_cmark::Options::ENABLE_TABLES)
                            .map(|e| match e {
                                // Raw HTML is shown as text, never as markup.
                                pulldown_cmark::Event::Html(t)
                                | pulldown_cmark::Event::InlineHtml(t) => {
                                    pulldown_cmark::Event::Text(t)
                                }
                                e => e,
                            });
                    let mut out = String::new();
                    pulldown_cmark::html::push_html(&mut out, events);
                    let _ = writeln!(h, "<div class=\"md\">{out}</div>");
                }
                Block::Csv { name, text } => h.push_str(&csv_table(name, text)),
                Block::Video { name, mime, bytes } => {
                    let src = format!("data:{mime};base64,{}", b64(bytes));
                    let _ = if mime.starts_with("video/") {
                        writeln!(
                            h,
                            "<figure><video controls loop muted autoplay playsinline src=\"{src}\" title=\"{n}\"></video><figcaption>{n}</figcaption></figure>",
                            n = escape(name)
                        )
                    } else {
                        writeln!(
                            h,
                            "<figure><img src=\"{src}\" alt=\"{n}\"><figcaption>{n}</figcaption></figure>",
                            n = escape(name)
                        )
                    };
                }
                Block::Figure { name, svg } => {
                    let _ = writeln!(
                        h,
                        "<figure><img class=\"plot\" src=\"data:image/svg+xml;base64,{}\" alt=\"{n}\"><figcaption>{n}</figcaption></figure>",
                        b64(svg),
                        n = escape(name)
                    );
                }
                Block::Link { name, what } => {
                    let _ = writeln!(
                        h,
                        "<p><a href=\"{n}\">{n}</a>: {}</p>",
                        escape(what),
                        n = escape(name)
                    );
                }
            }
        }
        h.push_str("</body></html>\n");
        h
    }

    /// Writes the page as `dir/report.html` (atomically) into a folder jetflex wrote, and
    /// records it in the folder's marker, so that the folder stays provably jetflex's (a later
    /// run may replace it). An existing `report.html` is replaced only if jetflex wrote it.
    ///
    /// # Errors
    ///
    /// [`Error::NotOurs`] for a `report.html` jetflex did not write; [`Error::Io`] when it
    /// cannot be written.
    pub fn write(&self, dir: &Path) -> Result<()> {
        super::may_replace_in(dir, &[REPORT])?;
        write_atomic(&dir.join(REPORT), self.html().as_bytes())?;
        super::record_in(dir, &[REPORT])
    }
}

/// The page's look: system fonts, nothing fetched.
const STYLE: &str = "body{font:15px/1.45 system-ui,sans-serif;max-width:1100px;margin:2em auto;\
padding:0 1em;color:#1c1e22}h1{font-size:1.6em}h2{font-size:1.2em;margin-top:1.6em}\
h1 code,h2 code{font-size:.85em}code,pre{font:13px/1.35 ui-monospace,monospace}pre{background:#f4f5f7;padding:.8em;overflow-x:auto}\
.command code{background:#f4f5f7;padding:.15em .35em}figure{margin:1em 0}img,video{max-width:100%}\
img.plot{width:100%;max-width:900px;border:1px solid #e3e5e8}figcaption{color:#666;font-size:.9em}\
table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #dcdfe3;padding:.2em .5em;\
text-align:right}th{background:#f4f5f7}caption{text-align:left;color:#666;padding:.3em 0}";

/// `text` with `&`, `<`, `>` and `"` escaped for HTML text and attributes.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// A CSV's text as an HTML table: its header, then at most [`MAX_TABLE_ROWS`] rows (the rest
/// counted in the caption). Fields are split on commas (jetflex's CSVs quote none).
fn csv_table(name: &str, text: &str) -> String {
    let mut lines = text.lines().filter(|l| !l.is_empty());
    let Some(header) = lines.next() else {
        return format!("<p>{} is empty.</p>\n", escape(name));
    };
    let rows: Vec<&str> = lines.collect();
    let shown = rows.len().min(MAX_TABLE_ROWS);
    let mut h = String::from("<table>");
    let caption = if shown < rows.len() {
        format!("{}: the first {shown} of {} rows", name, rows.len())
    } else {
        format!("{}: {} rows", name, rows.len())
    };
    let _ = write!(h, "<caption>{}</caption><tr>", escape(&caption));
    for f in header.split(',') {
        let _ = write!(h, "<th>{}</th>", escape(f));
    }
    h.push_str("</tr>\n");
    for r in &rows[..shown] {
        h.push_str("<tr>");
        for f in r.split(',') {
            let _ = write!(h, "<td>{}</td>", escape(f));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_markdown_html_is_shown_not_run() {
        let page = Page {
            title: "a <b> & \"c\"".into(),
            command: "jetflex run <x>".into(),
            blocks: vec![
                Block::Pre("1 < 2".into()),
                Block::Markdown(
                    "# T\n\n<script>alert(1)</script>\n\n| a | b |\n|---|---|\n| 1 | 2 |\n".into(),
                ),
                Block::Csv {
                    name: "s.csv".into(),
                    text: "x,y\n1,<2>\n".into(),
                },
            ],
        };
        let h = page.html();
        assert!(
            h.contains("<title>a &lt;b&gt; &amp; &quot;c&quot;</title>"),
            "{h}"
        );
        assert!(h.contains("<code>jetflex run &lt;x&gt;</code>"));
        assert!(h.contains("<pre>1 &lt; 2</pre>"));
        assert!(
            !h.contains("<script>") && h.contains("&lt;script&gt;"),
            "{h}"
        );
        assert!(
            h.contains("<td>1</td><td>2</td>"),
            "a markdown table renders: {h}"
        );
        assert!(h.contains("<td>&lt;2&gt;</td>"));
        assert!(
            !h.contains("http://") && !h.contains("https://"),
            "nothing from the network"
        );
    }

    #[test]
    fn a_long_csv_shows_its_first_rows_and_counts_the_rest() {
        let text: String = std::iter::once("k".to_string())
            .chain((0..MAX_TABLE_ROWS + 5).map(|k| k.to_string()))
            .collect::<Vec<_>>()
            .join("\n");
        let t = csv_table("big.csv", &text);
        assert_eq!(t.matches("<tr>").count(), MAX_TABLE_ROWS + 1);
        assert!(t.contains(&format!(
            "the first {MAX_TABLE_ROWS} of {} rows",
            MAX_TABLE_ROWS + 5
        )));
    }
}
