//! The message guard every front end puts on an error line (dtfel::text).

use dtfel::text::{MAX_ECHO, MAX_LINE, cut, echo, shortest, tidy};

#[test]
fn long_words_and_control_characters_are_tamed() {
    let long = "k".repeat(200_000);
    let t = tidy(&format!(
        "x.{long}: unknown field `{long}`, expected `name`"
    ));
    assert!(t.chars().count() < 460, "{}", t.len());
    assert!(t.contains("… unknown field `k"), "{t}");
    assert!(t.contains('…') && t.ends_with("expected `name`"));
    assert_eq!(tidy("a\u{1b}[31mred"), "a\\u{1b}[31mred");
    assert_eq!(cut("abc", 2), "ab…");
    assert_eq!(cut("ab", 2), "ab");
    let many = "word ".repeat(1000);
    assert!(tidy(&many).chars().count() <= MAX_LINE + 1);
}

#[test]
fn numbers_written_out_in_full_are_shortened() {
    let full = format!("{}", 1e308);
    assert_eq!(full.len(), 309);
    assert_eq!(
        tidy(&format!("x: {full} is too big")),
        "x: 1e308 is too big"
    );
    assert_eq!(tidy(&format!("(-{full}),")), "(-1e308),");
    // Short numbers are left as written.
    assert_eq!(tidy("steps 20, 0.25 and 12345"), "steps 20, 0.25 and 12345");
    assert_eq!(shortest(3.0), "3");
    assert_eq!(shortest(0.1), "0.1");
    assert_eq!(shortest(1e-300), "1e-300");
}

#[test]
fn an_echo_is_one_line_of_at_most_max_echo_characters() {
    let e = echo(&"é\n".repeat(500));
    assert!(!e.contains('\n'));
    // 200 characters kept (each newline escaped as two), then the ellipsis.
    assert_eq!(e.chars().count(), MAX_ECHO + MAX_ECHO / 2 + 1);
    assert!(e.ends_with('…'));
    assert_eq!(echo("short"), "short");
}
