//! Bad input never panics: random edits of the example files give Ok or a rendered error.
//! Every example file is edited (`which` modulo their number), among them the ABB files
//! with their `[definitions]`; a second generator writes random `[definitions]` tables
//! (names clashing, used before definition, in a bound, ...).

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
    fn random_edits_do_not_panic(which in 0usize..64, at in 0.0f64..1.0, len in 0usize..12,
                                 insert in "[ a-z0-9_=\"'\\[\\]{}()<>*/+,.\\\\\n-]{0,8}") {
        let files = examples();
        let text = &files[which % files.len()];
        let mut start = ((text.len() as f64) * at) as usize;
        while !text.is_char_boundary(start) { start -= 1; }
        let mut end = (start + len).min(text.len());
        while !text.is_char_boundary(end) { end -= 1; }
        let edited = format!("{}{}{}", &text[..start], insert, &text[end..]);
        if let Err(e) = pontryagin::problem_file::parse_problem("edited.toml", &edited) {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("error: "), "{msg}");
        }
    }
}

/// A small OCP with a `[definitions]` table and uses of it in several places.
const DEFS: &str = "[ocp]\ntf = \"T\"\n\n[constants]\nk = 2.0\n\n[definitions]\n@DEFS@\n[states]\nx = { initial = \"x0\", final = 1.0 }\nv = { initial = 0.0 }\n\n[controls]\nu = { lower = \"-umax\", upper = \"umax\" }\n\n[dynamics]\nx = \"v\"\nv = \"@USE@\"\n\n[cost]\nrunning = \"u^2 + e\"\n\n[[state_constraint]]\nconstraint = \"s <= 1\"\nmethod = \"fda\"\ndt = \"dt\"\n\n[homotopy.schedules]\nauto = [ { parameter = \"@STAGE@\", from = 0.0, to = 1.0 } ]\n";

/// Names that the definitions, the use sites and the stage pick from: definitions read by
/// the file (`T`, `x0`, `umax`, `e`, `s`, `dt`), declared names, reserved names, unknowns.
const NAMES: [&str; 14] = ["T", "x0", "umax", "e", "s", "dt", "k", "x", "u", "v", "t", "c", "pi", "zz"];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn random_definitions_do_not_panic(
        defs in proptest::collection::vec((0usize..14, proptest::collection::vec((0usize..14, 0usize..5), 1..4)), 0..8),
        use_site in proptest::collection::vec(0usize..14, 1..4),
        stage in 0usize..14,
    ) {
        const OPS: [&str; 5] = [" + ", "*", " - ", "/", "^"];
        let formula = |terms: &[(usize, usize)]| terms.iter().map(|(n, op)| format!("{}{}", NAMES[*n], OPS[*op])).collect::<String>() + "1";
        let table: String = defs.iter().map(|(name, terms)| format!("{} = \"{}\"\n", NAMES[*name], formula(terms))).collect();
        let use_formula = use_site.iter().map(|n| NAMES[*n]).collect::<Vec<_>>().join(" + ");
        let text = DEFS.replace("@DEFS@", &table).replace("@USE@", &use_formula).replace("@STAGE@", NAMES[stage]);
        if let Err(e) = pontryagin::problem_file::parse_problem("defs.toml", &text) {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("error: "), "{msg}");
        }
    }
}
