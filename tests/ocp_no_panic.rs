//! Bad input never panics: random edits of the example files give Ok or a rendered error.

use proptest::prelude::*;

fn examples() -> Vec<String> {
    let dir = format!("{}/examples", env!("CARGO_MANIFEST_DIR"));
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    v.sort();
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_edits_do_not_panic(which in 0usize..7, at in 0.0f64..1.0, len in 0usize..12,
                                 insert in "[ a-z0-9_=\"'\\[\\]{}()<>*/+,.\\\\\n-]{0,8}") {
        let files = examples();
        let text = &files[which % files.len()];
        let mut start = ((text.len() as f64) * at) as usize;
        while !text.is_char_boundary(start) { start -= 1; }
        let mut end = (start + len).min(text.len());
        while !text.is_char_boundary(end) { end -= 1; }
        let edited = format!("{}{}{}", &text[..start], insert, &text[end..]);
        if let Err(e) = pontryagin::ocp::parse_problem("edited.toml", &edited) {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("error: "), "{msg}");
        }
    }
}
