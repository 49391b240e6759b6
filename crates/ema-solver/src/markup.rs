//! Text placed in HTML or XML: the report's pages and the FMU's model description both write
//! names, units and descriptions through [`escape`], so the two agree on every character.
//!
//! Contract: the five characters markup gives a meaning (`&`, `<`, `>`, `"`, `'`) become
//! entity references that HTML and XML 1.0 both read (`&#39;` for the apostrophe: `&apos;` is
//! XML's and HTML5's, not HTML 4's); the control characters that neither allows become a
//! space; tab, line feed and carriage return stay (a `<pre>` block keeps its lines, and an XML
//! attribute's value reads them as spaces). The result is safe in element content and in an
//! attribute value in either quote.

/// `text` escaped for HTML or XML element content and attribute values (see the module
/// documentation).
///
/// ```
/// use ema_solver::markup::escape;
/// assert_eq!(escape(r#"<a href="x">Tom & Jerry's</a>"#),
///     "&lt;a href=&quot;x&quot;&gt;Tom &amp; Jerry&#39;s&lt;/a&gt;");
/// ```
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_markup_characters_become_references_both_languages_read() {
        assert_eq!(escape("&<>\"'"), "&amp;&lt;&gt;&quot;&#39;");
        // Already escaped text is escaped again: escaping is not idempotent by design.
        assert_eq!(escape("&amp;"), "&amp;amp;");
        assert_eq!(escape("°C, Ω, µm, ±250 V"), "°C, Ω, µm, ±250 V");
        assert_eq!(escape(""), "");
    }

    #[test]
    fn control_characters_neither_language_allows_become_spaces() {
        assert_eq!(escape("a\u{0}b\u{1b}c\u{7f}d\u{85}e"), "a b c d e");
        assert_eq!(escape("line\nnext\ttab\r"), "line\nnext\ttab\r");
    }

    #[test]
    fn nothing_escaped_closes_an_attribute_or_opens_a_tag() {
        for text in ["\" onload=\"x", "' onload='x", "</script><script>", "]]>"] {
            let escaped = escape(text);
            assert!(
                !escaped.contains(['"', '\'', '<', '>']),
                "{text} -> {escaped}"
            );
        }
    }
}
