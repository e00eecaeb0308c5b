//! The last guard on a message line, shared by every front end (the command
//! line prints it, the Python package raises it), so an error reads the same
//! everywhere: long words cut, control characters escaped, numbers written
//! out in full shortened (`1e308`). Pure text; nothing is printed here.

/// Longest user text echoed in a message, in characters.
pub const MAX_ECHO: usize = 200;

/// Longest error line, in characters (a safety net: every echo is cut to
/// [`MAX_ECHO`] first).
pub const MAX_LINE: usize = 1000;

/// `s` with control characters escaped (`\n`, `\u{1b}`) and cut to `max`
/// characters with an ellipsis, without reading more of `s` than needed.
pub fn cut(s: &str, max: usize) -> String {
    let mut out = String::new();
    for (n, c) in s.chars().enumerate() {
        if n >= max {
            out.push('…');
            return out;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// User text as echoed in messages: control characters escaped, cut to
/// [`MAX_ECHO`] characters.
pub fn echo(s: &str) -> String {
    cut(s, MAX_ECHO)
}

/// Characters of a word kept before it is cut: enough for any `f64` written
/// out in full (309 digits), so it can be shortened first.
const MAX_WORD: usize = 400;

/// The last guard on a message line: every word (run of non-blank
/// characters, e.g. an echoed key) cut to [`MAX_ECHO`] characters, control
/// characters escaped, the whole cut to [`MAX_LINE`].
pub fn tidy(msg: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let mut word_len = 0usize;
    let mut total = 0usize;
    let flush = |out: &mut String, word: &mut String, len: &mut usize| {
        out.push_str(&cut(&short_numbers(word), MAX_ECHO));
        word.clear();
        *len = 0;
    };
    for c in msg.chars() {
        if total > MAX_LINE + MAX_ECHO {
            break;
        }
        if c == ' ' {
            flush(&mut out, &mut word, &mut word_len);
            out.push(' ');
            total += 1;
        } else if word_len <= MAX_WORD {
            word.push(c);
            word_len += 1;
            total += 1;
        }
    }
    flush(&mut out, &mut word, &mut word_len);
    cut(&out, MAX_LINE)
}

/// The shortest text that reads back as `x` (`1e308`, `0.1`, `3`): Rust's
/// `Display` writes 1e308 with 309 digits.
pub fn shortest(x: f64) -> String {
    let s = format!("{x:?}");
    match s.strip_suffix(".0") {
        Some(t) => t.to_string(),
        None => s,
    }
}

/// A word with long runs of digits (a number written out in full, e.g. 1e308
/// by `Display`) rewritten in shortest round-trip form.
fn short_numbers(word: &str) -> String {
    let is_num = |c: char| c.is_ascii_digit() || c == '.' || c == '-';
    let mut out = String::new();
    let mut rest = word;
    while let Some(start) = rest.find(is_num) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let end = tail.find(|c: char| !is_num(c)).unwrap_or(tail.len());
        let run = &tail[..end];
        match run.parse::<f64>() {
            Ok(x) if run.len() > 24 && x.is_finite() => out.push_str(&shortest(x)),
            _ => out.push_str(run),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}
