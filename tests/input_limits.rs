//! Input size is bounded (issue #16): a file past the size limit (or an endless one) and a
//! formula that explodes once its definitions are written out are located errors, not an
//! unbounded allocation.

use pontryagin::problem_file::read_problem_file;

#[test]
fn an_endless_file_is_refused_at_the_size_limit() {
    let e = read_problem_file(std::path::Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(e.contains("larger than 16 MiB"), "{e}");
}

#[test]
fn a_doubling_chain_of_definitions_is_refused_where_it_crosses_the_limit() {
    // d_k = d_{k-1}^2 + d_{k-1}: the printed size is 3^k + ..., past 10^6 terms at k = 12.
    let mut text = String::from("[ocp]\nname = \"big\"\ntf = 1.0\n\n[definitions]\nd0 = \"x\"\n");
    for k in 1..=30 {
        text.push_str(&format!("d{k} = \"d{p}*d{p} + d{p}\"\n", p = k - 1));
    }
    text.push_str("\n[states]\nx = { initial = 0.0, final = 1.0 }\n\n[controls]\nu = {}\n\n");
    text.push_str("[dynamics]\nx = \"u + d30\"\n\n[cost]\nrunning = \"u^2\"\n");
    let dir = std::env::temp_dir().join(format!("pontryagin-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.toml");
    std::fs::write(&path, &text).unwrap();
    let e = read_problem_file(&path).unwrap_err().to_string();
    // d12 is on line 18 of the file (d0 on line 6).
    assert!(e.contains("the formula in the definition `d12` has 1062881 terms"), "{e}");
    assert!(e.contains("big.toml:18:"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
