//! Tests of the expansion on token streams: insta snapshots of the whole expansion of models
//! declared in `tests/src/models/` (formatted with prettyplease), and its timing.

use proc_macro2::TokenStream;
use quote::ToTokens;

use crate::expand::expand;

/// The expansion of the model in `source` (one `#[costate::model]` module), formatted.
fn expanded(source: &str) -> String {
    let file: syn::File = syn::parse_str(source).expect("the model file parses");
    let Some(syn::Item::Mod(mut module)) = file.items.into_iter().next() else {
        panic!("the model file starts with its module");
    };
    module.attrs.retain(|a| !a.path().is_ident("costate") && a.path().segments.len() < 2);
    let tokens = expand(TokenStream::new(), module.into_token_stream());
    let file: syn::File = syn::parse2(tokens).expect("the expansion parses as a file");
    prettyplease::unparse(&file)
}

const CARTPOLE: &str = include_str!("../../tests/src/models/cartpole.rs");
const UNICYCLE: &str = include_str!("../../tests/src/models/unicycle.rs");

#[test]
fn cartpole_expansion() {
    insta::assert_snapshot!(expanded(CARTPOLE));
}

#[test]
fn unicycle_expansion() {
    insta::assert_snapshot!(expanded(UNICYCLE));
}

#[test]
fn expansion_has_no_errors_and_no_panicking_constructs() {
    for source in [CARTPOLE, UNICYCLE] {
        let text = expanded(source);
        for bad in ["compile_error", "unwrap", "expect(", "panic", "unsafe", "Vec<", "Vec::", "vec!"] {
            assert!(!text.contains(bad), "the expansion contains `{bad}`");
        }
    }
}

/// The time the cart-pole expansion takes (run with `cargo test -p costate-model-dsl --release
/// -- --ignored --nocapture expansion_time`): a measurement to read, not a check.
#[test]
#[ignore]
fn expansion_time() {
    let file: syn::File = syn::parse_str(CARTPOLE).expect("parses");
    let Some(syn::Item::Mod(module)) = file.items.into_iter().next() else {
        panic!("module");
    };
    let tokens = module.into_token_stream();
    let mut times = Vec::new();
    for _ in 0..11 {
        let start = std::time::Instant::now();
        let out = expand(TokenStream::new(), tokens.clone());
        times.push(start.elapsed().as_secs_f64());
        assert!(!out.is_empty());
    }
    times.sort_by(f64::total_cmp);
    println!("cart-pole expansion: median {:.1} ms over 11 runs", times[5] * 1e3);
}
