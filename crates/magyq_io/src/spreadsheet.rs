//! What spreadsheet exports add to a CSV: a UTF-8 byte order mark, a `sep=;` first line
//! (Excel's separator declaration) and numbers written with a decimal comma.

/// The UTF-8 byte order mark some editors put before the first line.
const BOM: char = '\u{feff}';

/// `text` without a leading byte order mark.
pub(crate) fn strip_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// The separator a `sep=X` line declares (`sep=;`, `"sep=;"`, any case), if `text` is one.
pub(crate) fn separator_line(text: &str) -> Option<char> {
    let t = text.trim();
    let t = t.strip_prefix('"').and_then(|t| t.strip_suffix('"')).unwrap_or(t);
    let rest = t.get(..4).filter(|p| p.eq_ignore_ascii_case("sep=")).map(|_| &t[4..])?;
    let mut chars = rest.chars();
    let sep = if rest == "\\t" { '\t' } else { chars.next()? };
    (rest == "\\t" || chars.next().is_none()).then_some(sep)
}

/// True when `field` reads as a number once a single comma is taken as the decimal point
/// (`9,81`, `-0,5`, `1,2e-3`): a spreadsheet exported in a locale with decimal commas.
pub(crate) fn looks_like_decimal_comma(field: &str) -> bool {
    let f = field.trim().trim_matches('"');
    let Some((int, frac)) = f.split_once(',') else { return false };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let int = int.strip_prefix(['-', '+']).unwrap_or(int);
    let mantissa = frac.split(['e', 'E']).next().unwrap_or(frac);
    digits(int) && digits(mantissa) && f.replacen(',', ".", 1).parse::<f64>().is_ok()
}

/// The reason for a field that failed to parse: a decimal-comma note, or `fallback`.
pub(crate) fn parse_reason(field: &str, fallback: &str) -> String {
    if looks_like_decimal_comma(field) {
        "looks like a decimal comma: export the spreadsheet with '.' as the decimal separator"
            .to_owned()
    } else {
        fallback.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separator_lines() {
        assert_eq!(separator_line("sep=;"), Some(';'));
        assert_eq!(separator_line("\"SEP=,\""), Some(','));
        assert_eq!(separator_line("sep=\\t"), Some('\t'));
        assert_eq!(separator_line("sep=;;"), None);
        assert_eq!(separator_line("t,gx"), None);
        assert_eq!(separator_line("sep="), None);
    }

    #[test]
    fn decimal_commas() {
        for f in ["9,81", "-0,5", "\"1,25e-3\"", " 3,0 "] {
            assert!(looks_like_decimal_comma(f), "{f}");
        }
        for f in ["9.81", "abc", "1,2,3", ",5", "5,", "1;2"] {
            assert!(!looks_like_decimal_comma(f), "{f}");
        }
        assert_eq!(strip_bom("\u{feff}t,gx"), "t,gx");
    }
}
