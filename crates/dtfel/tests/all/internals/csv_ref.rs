//! src/sim/csv_ref.rs

use dtfel::Result;
use dtfel::sim::csv_ref::*;

fn col(text: &str, c: Option<&str>, h: Option<bool>) -> Result<Vec<f64>> {
    column("r.csv", text.as_bytes(), c, h)
}

fn msg(r: Result<Vec<f64>>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn a_row_with_a_number_is_data_not_a_header() {
    // Issue 12: row 1 with one non-numeric cell was taken as a header,
    // shifting the reference by one step.
    assert!(msg(col("x,1\n2,3\n", None, None)).contains("line 1: 'x' is not a number"));
    assert_eq!(col("t,x\n1,2\n3,4\n", None, None).unwrap(), vec![1.0, 3.0]);
    assert_eq!(
        col("t,x\n1,2\n3,4\n", Some("x"), None).unwrap(),
        vec![2.0, 4.0]
    );
    assert_eq!(col("1\n2\n", None, None).unwrap(), vec![1.0, 2.0]);
    // The section decides when it says so.
    assert_eq!(col("7\n2\n", None, Some(true)).unwrap(), vec![2.0]);
    assert!(msg(col("a\n2\n", None, Some(false))).contains("line 1: 'a'"));
    assert!(msg(col("1,2\n", Some("x"), None)).contains("needs a header row"));
    assert!(msg(col("a,b\n1,2\n", Some("c"), None)).contains("no column 'c' (columns: a, b)"));
}

#[test]
fn a_byte_order_mark_is_ignored() {
    assert_eq!(
        column("r.csv", b"\xEF\xBB\xBF0.5\n1\n", None, None).unwrap(),
        vec![0.5, 1.0]
    );
    assert_eq!(
        column("r.csv", b"\xEF\xBB\xBFx\n0.5\n", Some("x"), None).unwrap(),
        vec![0.5]
    );
}

#[test]
fn line_numbers_count_blank_lines() {
    let e = msg(col("1\n\n\n2\nzz\n", None, None));
    assert!(e.contains("line 5: 'zz'"), "{e}");
    let e = msg(col("h\n\n1\n\ninf\n", None, None));
    assert!(e.contains("line 5: 'inf' is not finite"), "{e}");
    let e = msg(col("a,b\n1,2\n3\n", Some("b"), None));
    assert!(e.contains("line 3: no column 2"), "{e}");
    assert_eq!(col("\n\n1\n\n2\n\n", None, None).unwrap(), vec![1.0, 2.0]);
}

#[test]
fn empty_and_malformed() {
    assert!(msg(col("", None, None)).contains("no rows"));
    assert!(msg(col("\n \n", None, None)).contains("no rows"));
    assert!(msg(col("x\n", None, None)).contains("no values"));
    assert!(msg(column("r.csv", b"1\n\xff\n", None, None)).contains("line 2: not UTF-8"));
    let e = msg(col("1\n2\n", None, None).and_then(|_| col("q", None, Some(false))));
    assert!(e.starts_with("reference.file: r.csv: line 1"), "{e}");
}
