//! The HTML page: the report's data as JSON, the vendored uPlot
//! (src/report/vendor, MIT; README's "Report" says how to update it) and
//! the page's own script and style, all inline, so the file opens from
//! `file://` with no network.

use super::Report;

const UPLOT_JS: &str = include_str!("vendor/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("vendor/uPlot.min.css");
const SCRIPT: &str = include_str!("report.js");
const STYLE: &str = include_str!("report.css");
/// How a page says it is a report, so that rewriting one needs no --force.
const GENERATOR: &str = r#"<meta name="generator" content="gpu-align report">"#;

pub fn is_report(bytes: &[u8]) -> bool {
    bytes
        .windows(GENERATOR.len())
        .take(2048)
        .any(|w| w == GENERATOR.as_bytes())
}

/// JSON safe inside `<script>`: no `</` can close it early (`<\/` is the
/// same string to a JSON parser).
fn json_in_script(json: &str) -> String {
    json.replace("</", "<\\/")
}

pub fn render(report: &Report) -> String {
    let data = serde_json::to_string(report).expect("a report always serialises");
    let title = crate::escape::html(&format!("{} — gpu-align report", report.title));
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n{GENERATOR}\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>\n{UPLOT_CSS}\n{STYLE}\n</style>\n</head>\n<body>\n\
         <main id=\"report\"></main>\n\
         <script type=\"application/json\" id=\"report-data\">{}</script>\n\
         <script>\n{}\n</script>\n<script>\n{}\n</script>\n</body>\n</html>\n",
        json_in_script(&data),
        UPLOT_JS,
        SCRIPT,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_page_knows_itself_and_keeps_scripts_closed() {
        let report = Report {
            title: "a </script> b".into(),
            kind: "run".into(),
            sections: vec![super::super::Section::Note {
                text: "</script><script>alert(1)</script>".into(),
            }],
            player_at: 0,
        };
        let html = render(&report);
        assert!(is_report(html.as_bytes()));
        assert!(!is_report(b"<html>my own page</html>"));
        assert_eq!(html.matches("</script>").count(), 3);
        assert!(html.contains("<title>a &lt;/script&gt; b — gpu-align report</title>"));
        // The scripts go in as they are: neither may hold a closing tag.
        for script in [UPLOT_JS, SCRIPT] {
            assert!(!script.to_lowercase().contains("</script"));
        }
    }
}
