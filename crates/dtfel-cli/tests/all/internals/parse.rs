//! src/parse.rs

use dtfel_cli::test_support::parse::*;

#[test]
fn lists() {
    assert_eq!(number_list("--num", "-0.5 1").unwrap(), vec![-0.5, 1.0]);
    assert_eq!(number_list("--num", "-0.5,1").unwrap(), vec![-0.5, 1.0]);
    assert_eq!(
        number_list("--num", " 1, 2  3 ").unwrap(),
        vec![1.0, 2.0, 3.0]
    );
    assert!(number_list("--num", "").is_err());
    for bad in ["1,0.5,,0.3", ",1", "1,", "1, ,2"] {
        let e = number_list("--num", bad).unwrap_err().to_string();
        assert!(e.contains("empty value"), "{bad}: {e}");
    }
    assert_eq!(number_list("--num", "1 2, 3").unwrap(), vec![1.0, 2.0, 3.0]);
    assert!(number_list("--num", "1 x").is_err());
    assert!(number_list("--num", "nan").is_err());
    assert!(number_list("--num", "1 inf").is_err());
    let long = vec!["1"; MAX_LIST + 1].join(" ");
    let e = number_list("--gains", &long).unwrap_err().to_string();
    assert_eq!(
        e,
        format!("--gains: {} values (at most {MAX_LIST})", MAX_LIST + 1)
    );
    assert_eq!(
        number_list("--num", &vec!["1"; MAX_LIST].join(","))
            .unwrap()
            .len(),
        MAX_LIST
    );
}
