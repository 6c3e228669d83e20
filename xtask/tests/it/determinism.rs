//! Determinism: the same profile gives byte-identical datasets whatever the thread count.

use crate::{TempDir, assert_same_tree, gen_fixture, ok, tree, xtask};

#[test]
fn gen_is_byte_identical_on_one_and_two_threads() {
    let f = gen_fixture();
    let tmp = TempDir::new("det-gen");
    let out = tmp.path().join("two");
    let mut c = xtask(2);
    c.args(["gen", "--threads", "2", "--profile"]).arg(&f.profile).arg("--out").arg(&out);
    ok(c);
    let (a, b) = (tree(&f.reference), tree(&out));
    assert!(a.keys().any(|k| k.ends_with(".safetensors")), "the reference holds no shard");
    assert_same_tree(&a, &b, "1 thread vs 2 threads");
}

#[test]
fn train_is_byte_identical_on_one_and_two_threads() {
    let tmp = TempDir::new("det-train");
    let two = tmp.path().join("two");
    ok(crate::train_cmd(&two, 2, false));
    let a = crate::model_bytes(crate::train_fixture());
    assert!(a.contains_key(hof_net::WEIGHTS_FILE), "{:?}", a.keys());
    assert_same_tree(&a, &crate::model_bytes(&two), "xtask train on 1 vs 2 threads");
}
