//! The macro fuzzed: random declarations from `costate-fuzz` and mutations of them, each run
//! through [`expand`] as a library function (no rustc per case).
//!
//! Properties, per case:
//! - the expansion never panics (a proc-macro panic is an error without a span);
//! - an expansion that reports errors reports each with a message and a span inside the
//!   input (its text is the input's at that range: not the call site, not a token the macro
//!   made up);
//! - a valid declaration (unmutated) expands without errors into a file that parses.
//!
//! `FUZZ_CASES` sets the number of declarations generated (default 1,000: 10^4 cases, each
//! checked as written and in [`MUTATIONS`] mutated forms) and `FUZZ_SEED` the first seed.
//! `FUZZ_FULL_EVERY=N` (default 1, what CI runs) expands every N-th declaration (its seed a
//! multiple of N) and its mutated forms in full, and the others to [`Depth::Checks`]: parsed,
//! interpreted and checked, every error a user can meet reported and checked, but nothing
//! differentiated or emitted, and so no file parsed. The derivatives, their emission and the
//! parse of the expansion are about 90% of a full case's time (9.3 against 82 ms of CPU per
//! declaration on seeds 1..201), so `scripts/fuzz_macro.sh` runs 10^6 declarations with
//! `FUZZ_FULL_EVERY=10`: the first two properties on every case (the derivatives' no-panic on
//! a tenth), the third on a tenth of the declarations. It runs in chunks, one process each (proc-macro2's span table
//! grows with every parsed input, per thread).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use costate_fuzz::{Mutator, Rng, declaration};
use proc_macro2::{Span, TokenStream, TokenTree};

use crate::expand::{Depth, expansion};

/// Mutated forms checked per declaration.
const MUTATIONS: usize = 9;

/// What one case did.
#[derive(Debug, PartialEq, Eq)]
enum Outcome {
    /// Expanded without errors.
    Expanded,
    /// Passed every check ([`Depth::Checks`]: not expanded further).
    Checked,
    /// Reported errors, each well-formed.
    Rejected(usize),
    /// The mutated text is not a token stream (an unbalanced delimiter): rustc stops first.
    NotTokens,
}

/// The `compile_error!` invocations of `out`: the span of each one's `compile_error` ident, of
/// its braces and its message.
fn compile_errors(out: TokenStream) -> Vec<(Span, Span, String)> {
    let mut found = Vec::new();
    let tokens: Vec<TokenTree> = out.into_iter().collect();
    for (i, t) in tokens.iter().enumerate() {
        match t {
            TokenTree::Ident(id) if id == "compile_error" => {
                if let Some(TokenTree::Group(g)) = tokens.get(i + 2) {
                    let message = g.stream().to_string();
                    found.push((id.span(), g.span(), message));
                }
            }
            TokenTree::Group(g) => found.extend(compile_errors(g.stream())),
            _ => {}
        }
    }
    found
}

/// Whether `span` covers text of `source` (its own text there).
fn inside(span: Span, source: &str) -> bool {
    let r = span.byte_range();
    !r.is_empty() && r.end <= source.len() && span.source_text().as_deref() == source.get(r)
}

/// Runs one case to `depth`: `Err` with what went wrong.
fn case(source: &str, valid: bool, depth: Depth) -> Result<Outcome, String> {
    let Ok(item) = source.parse::<TokenStream>() else {
        return if valid {
            Err("the generator's declaration does not tokenize".into())
        } else {
            Ok(Outcome::NotTokens)
        };
    };
    let expand = |depth| {
        catch_unwind(AssertUnwindSafe(|| {
            expansion(TokenStream::new(), item.clone(), depth)
        }))
        .map_err(|e| {
            let what = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            format!("the expansion panicked: {what}")
        })
    };
    let out = expand(depth)?;
    if depth == Depth::Full {
        // what the sample rate of the others rests on: the checks refuse what the whole
        // expansion refuses, with the same errors
        let messages = |out: &Result<TokenStream, TokenStream>| match out {
            Ok(_) => None,
            Err(errors) => Some(
                compile_errors(errors.clone())
                    .into_iter()
                    .map(|e| e.2)
                    .collect::<Vec<_>>(),
            ),
        };
        if messages(&expand(Depth::Checks)?) != messages(&out) {
            return Err("the checks alone report other errors than the whole expansion".into());
        }
    }
    let out = match out {
        Ok(_) if depth == Depth::Checks => return Ok(Outcome::Checked),
        Ok(tokens) => {
            syn::parse2::<syn::File>(tokens)
                .map_err(|e| format!("the expansion does not parse: {e}"))?;
            return Ok(Outcome::Expanded);
        }
        Err(out) => out,
    };
    let errors = compile_errors(out);
    if errors.is_empty() {
        return Err("refused without a compile_error!".into());
    }
    if valid {
        return Err(format!("a valid declaration was refused: {}", errors[0].2));
    }
    for (start, end, message) in &errors {
        let text = message.trim_matches(|c| c == '"' || c == ' ');
        if text.is_empty() {
            return Err("an error without a message".into());
        }
        if !inside(*start, source) || !inside(*end, source) {
            return Err(format!("the error {message} is not spanned on the input"));
        }
    }
    Ok(Outcome::Rejected(errors.len()))
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The tally of a range of seeds.
#[derive(Default)]
struct Tally {
    expanded: usize,
    checked: usize,
    rejected: usize,
    not_tokens: usize,
    slowest: (Duration, u64),
    failures: Vec<String>,
}

/// Fuzzes the declarations of `seeds`, those whose seed is a multiple of `full_every` (and
/// their mutated forms) expanded in full, the others to [`Depth::Checks`].
fn run(seeds: std::ops::Range<u64>, full_every: u64) -> Tally {
    let mut t = Tally::default();
    for seed in seeds {
        let depth = if seed % full_every == 0 {
            Depth::Full
        } else {
            Depth::Checks
        };
        let d = declaration(seed, "fuzzed");
        let mut rng = Rng::new(seed ^ 0x5bd1_e995);
        let mutator = Mutator::new(&d.source);
        let sources = std::iter::once((d.source.clone(), true))
            .chain((0..MUTATIONS).map(|_| (mutator.mutate(&mut rng), false)));
        for (source, valid) in sources {
            let clock = Instant::now();
            match case(&source, valid, depth) {
                Ok(Outcome::Expanded) => t.expanded += 1,
                Ok(Outcome::Checked) => t.checked += 1,
                Ok(Outcome::Rejected(_)) => t.rejected += 1,
                Ok(Outcome::NotTokens) => t.not_tokens += 1,
                Err(e) => t.failures.push(format!("seed {seed}: {e}\n{source}")),
            }
            if clock.elapsed() > t.slowest.0 {
                t.slowest = (clock.elapsed(), seed);
            }
        }
    }
    t
}

#[test]
fn the_macro_survives_random_and_mutated_declarations() {
    // the panics caught are reported below, not printed
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let (declarations, first) = (env("FUZZ_CASES", 1_000), env("FUZZ_SEED", 0));
    let full_every = env("FUZZ_FULL_EVERY", 1).max(1);
    let clock = Instant::now();
    // two threads: the machines here have two cores
    let half = first + declarations / 2;
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| run(first..half, full_every));
        let b = run(half..first + declarations, full_every);
        (a.join().expect("the fuzzing thread"), b)
    });
    std::panic::set_hook(hook);
    let slowest = if a.slowest.0 > b.slowest.0 {
        a.slowest
    } else {
        b.slowest
    };
    let failures: Vec<String> = a.failures.into_iter().chain(b.failures).collect();
    let expanded = a.expanded + b.expanded;
    let checked = a.checked + b.checked;
    let rejected = a.rejected + b.rejected;
    println!(
        "FUZZ declarations generated {declarations} (seeds {first}..{}, every {full_every} \
         expanded in full), cases {}: expanded {expanded}, checked only {checked}, rejected \
         {rejected}, not tokens {}, failures {}; {:.1} s, slowest {:.1} ms (seed {})",
        first + declarations,
        declarations as usize * (1 + MUTATIONS),
        a.not_tokens + b.not_tokens,
        failures.len(),
        clock.elapsed().as_secs_f64(),
        slowest.0.as_secs_f64() * 1e3,
        slowest.1
    );
    let mut kinds: Vec<(String, usize)> = Vec::new();
    for f in &failures {
        let kind = f
            .lines()
            .next()
            .unwrap_or_default()
            .split_once(": ")
            .map_or("", |k| k.1);
        match kinds.iter_mut().find(|k| k.0 == kind) {
            Some(k) => k.1 += 1,
            None => kinds.push((kind.to_string(), 1)),
        }
    }
    for (kind, n) in &kinds {
        println!("FAILURE x{n}: {kind}");
    }
    assert!(
        failures.is_empty(),
        "{} failures; the first:\n{}",
        failures.len(),
        failures
            .iter()
            .take(3)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n\n")
    );
    assert!(
        expanded + checked >= declarations as usize && rejected > 0,
        "the cases exercised both outcomes"
    );
}

/// Found by the fuzzing (seeds 623, 681, 938): an empty statement, `let t = 1.0;;`, which rustc
/// accepts, was refused with a "not supported" error on an empty expression (no token of the
/// input under it).
#[test]
fn an_empty_statement_is_accepted() {
    let source = "pub mod m {
        #[state] pub struct State { pub p: f64 }
        #[control] pub struct Control { pub f: f64 }
        #[dynamics(discrete)]
        pub fn f(x: &State, u: &Control) -> State { let t = x.p + u.f;; State { p: t } }
    }";
    assert_eq!(case(source, true, Depth::Full), Ok(Outcome::Expanded));
}
