//! Pass 1 of the URDF reader: the raw text, before any parser (see the module docs of `urdf`).

use super::*;

/// Refuses documents too large, too deep, with too many elements or not one root element, by
/// following RustyXML's tokenizer state for state (`xml::Parser`, RustyXML 0.3) and counting the
/// elements it would open and close. Where that tokenizer would stop with an error the scan goes on
/// from outside any tag, counting only: it can then find more (never fewer) elements and levels than
/// the parser reaches.
pub(super) fn check_text(xml: &str) -> Result<()> {
    if xml.len() > MAX_DOCUMENT_BYTES {
        return Err(too_large(&format!("{} bytes", xml.len())));
    }
    #[derive(Clone, Copy, PartialEq)]
    enum S {
        Outside,
        TagOpened,
        Pi { question: bool },
        TagName,
        CloseTagName,
        InTag,
        AttrName { space: bool },
        ExpectDelimiter,
        AttrValue(char),
        ExpectClose,
        ExpectSpaceOrClose,
        Exclamation,
        CdataOpening(u8),
        Cdata(u8),
        CommentOpening,
        Comment(u8),
        CommentEnd,
        Doctype(u8),
    }
    enum Ev {
        Nothing,
        Start,
        End,
        Fail,
    }
    let (mut depth, mut elements, mut roots, mut line) = (0usize, 0usize, 0usize, 1usize);
    let mut failed = false;
    let mut st = S::Outside;
    for c in xml.chars() {
        if c == '\n' {
            line += 1;
        }
        let ws = matches!(c, ' ' | '\t' | '\r' | '\n');
        let (next, ev) = match st {
            S::Outside => match c {
                '<' => (S::TagOpened, Ev::Nothing),
                _ if depth == 0 && !ws && c != '\u{feff}' && !failed => {
                    return Err(Error::Urdf(format!("malformed XML: text outside the root element at line {line}")))
                }
                _ => (S::Outside, Ev::Nothing),
            },
            S::TagOpened => match c {
                '?' => (S::Pi { question: false }, Ev::Nothing),
                '!' => (S::Exclamation, Ev::Nothing),
                '/' => (S::CloseTagName, Ev::Nothing),
                _ => (S::TagName, Ev::Nothing),
            },
            S::Pi { question } => match c {
                '?' => (S::Pi { question: true }, Ev::Nothing),
                '>' if question => (S::Outside, Ev::Nothing),
                _ => (st, Ev::Nothing),
            },
            S::TagName => match c {
                '/' => (S::ExpectClose, Ev::Start),
                '>' => (S::Outside, Ev::Start),
                _ if ws => (S::InTag, Ev::Nothing),
                _ => (st, Ev::Nothing),
            },
            S::CloseTagName => match c {
                '>' => (S::Outside, Ev::End),
                _ if ws => (S::ExpectSpaceOrClose, Ev::End),
                _ => (st, Ev::Nothing),
            },
            S::InTag => match c {
                '/' => (S::ExpectClose, Ev::Start),
                '>' => (S::Outside, Ev::Start),
                _ if ws => (st, Ev::Nothing),
                _ => (S::AttrName { space: false }, Ev::Nothing),
            },
            S::AttrName { space } => match c {
                '=' => (S::ExpectDelimiter, Ev::Nothing),
                _ if ws => (S::AttrName { space: true }, Ev::Nothing),
                _ if !space => (st, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::ExpectDelimiter => match c {
                '"' | '\'' => (S::AttrValue(c), Ev::Nothing),
                _ if ws => (st, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::AttrValue(delimiter) => (if c == delimiter { S::InTag } else { st }, Ev::Nothing),
            S::ExpectClose => match c {
                '>' => (S::Outside, Ev::End),
                _ => (S::Outside, Ev::Fail),
            },
            S::ExpectSpaceOrClose => match c {
                '>' => (S::Outside, Ev::Nothing),
                _ if ws => (st, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Exclamation => match c {
                '-' => (S::CommentOpening, Ev::Nothing),
                '[' => (S::CdataOpening(0), Ev::Nothing),
                'D' => (S::Doctype(0), Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::CdataOpening(k) => match (c, k) {
                ('[', 5) => (S::Cdata(0), Ev::Nothing),
                (_, _) if k < 5 && c == ['C', 'D', 'A', 'T', 'A'][k as usize] => (S::CdataOpening(k + 1), Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Cdata(brackets) => match c {
                // RustyXML counts a run of ']' in a u8 (and overflows at 256).
                ']' if brackets >= MAX_CDATA_BRACKETS => {
                    return Err(Error::Urdf(format!(
                        "malformed XML: more than {MAX_CDATA_BRACKETS} ']' in a row inside CDATA at line {line}"
                    )))
                }
                ']' => (S::Cdata(brackets + 1), Ev::Nothing),
                '>' if brackets >= 2 => (S::Outside, Ev::Nothing),
                _ => (S::Cdata(0), Ev::Nothing),
            },
            S::CommentOpening => match c {
                '-' => (S::Comment(0), Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Comment(dashes) => match c {
                '-' if dashes == 1 => (S::CommentEnd, Ev::Nothing),
                '-' => (S::Comment(1), Ev::Nothing),
                _ => (S::Comment(0), Ev::Nothing),
            },
            S::CommentEnd => match c {
                '>' => (S::Outside, Ev::Nothing),
                _ => (S::Outside, Ev::Fail),
            },
            S::Doctype(k) => match k {
                0..=5 if c == ['O', 'C', 'T', 'Y', 'P', 'E'][k as usize] => (S::Doctype(k + 1), Ev::Nothing),
                0..=5 => (S::Outside, Ev::Fail),
                6 if ws => (S::Doctype(7), Ev::Nothing),
                6 => (S::Outside, Ev::Fail),
                _ if c == '>' => (S::Outside, Ev::Nothing),
                _ => (st, Ev::Nothing),
            },
        };
        st = next;
        match ev {
            Ev::Nothing => {}
            Ev::Fail => failed = true,
            Ev::Start => {
                if depth == 0 {
                    roots += 1;
                    if roots > 1 && !failed {
                        return Err(Error::Urdf(format!(
                            "malformed XML: a second top-level element at line {line}; a URDF document has one <robot> element"
                        )));
                    }
                }
                depth += 1;
                elements += 1;
                if depth > MAX_DEPTH {
                    return Err(Error::Urdf(format!(
                        "elements nested more than {MAX_DEPTH} deep (MAX_DEPTH) at line {line}; a URDF needs about 5 levels"
                    )));
                }
                if elements > MAX_ELEMENTS {
                    return Err(Error::Urdf(format!("more than {MAX_ELEMENTS} XML elements (MAX_ELEMENTS) by line {line}")));
                }
            }
            Ev::End => depth = depth.saturating_sub(1),
        }
    }
    Ok(())
}
