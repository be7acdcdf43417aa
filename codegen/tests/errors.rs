//! Misuse of the API is a typed error, never a panic.

use costate_codegen::{Error, FunctionBuilder, Graph};

#[test]
fn differentiating_with_respect_to_a_non_symbol() {
    let g = Graph::new();
    let x = g.symbol("x");
    let y = x.sin();
    let err = g.jacobian(&[y], &[x, y]).unwrap_err();
    assert!(matches!(err, Error::NotASymbol { index: 1, .. }), "{err}");
    assert!(matches!(
        g.gradient(y, &[g.constant(2.0)]),
        Err(Error::NotASymbol { index: 0, .. })
    ));
    assert!(matches!(
        g.hessian(y, &[x, x]),
        Err(Error::DuplicateSymbol { .. })
    ));
    assert!(err.to_string().contains("must be a symbol"));
}

#[test]
fn mismatched_lengths() {
    let g = Graph::new();
    let x = g.symbols("x", 2);
    let f = [x[0] * x[1], x[0] + x[1]];
    let lam = g.symbols("lam", 3);
    let err = g.lambda_hessian(&f, &lam, &x).unwrap_err();
    assert_eq!(
        err,
        Error::LengthMismatch {
            context: "Graph::lambda_hessian lambda",
            expected: 2,
            found: 3
        }
    );
    assert!(matches!(
        g.reverse(&f, &lam[..1], &x),
        Err(Error::LengthMismatch { .. })
    ));
    let tape = g.tape(&f, &x).unwrap();
    assert!(matches!(
        tape.eval(&[1.0]),
        Err(Error::LengthMismatch { .. })
    ));
}

#[test]
fn unknown_and_unbound_names() {
    let g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let f = x * y;
    assert_eq!(
        g.eval_named(&[f], &[("z", 1.0)]),
        Err(Error::UnknownSymbol("z".into()))
    );
    assert_eq!(
        g.eval_named(&[f], &[("x", 1.0)]),
        Err(Error::UnboundSymbol("y".into()))
    );
    assert_eq!(g.eval_named(&[f], &[("x", 2.0), ("y", 3.0)]), Ok(vec![6.0]));
}

#[test]
fn expressions_of_another_graph() {
    let (g, h) = (Graph::new(), Graph::new());
    let x = g.symbol("x");
    let y = h.symbol("y");
    assert!(matches!(
        g.jacobian(&[x], &[y]),
        Err(Error::ForeignExpr { .. })
    ));
    assert!(matches!(g.eval(&[y], &[]), Err(Error::ForeignExpr { .. })));
}

#[test]
fn emission_errors() {
    let g = Graph::new();
    let x = g.symbols("x", 2);
    let f = [x[0] * x[1]];
    let emit = |b: FunctionBuilder<'_>| b.emit().map(|_| ()).unwrap_err();

    let free = emit(
        FunctionBuilder::new(&g, "f")
            .input("x", &x[..1])
            .output_vector("y", &f),
    );
    assert_eq!(
        free,
        Error::FreeSymbol {
            function: "f".into(),
            symbol: "x[1]".into()
        }
    );
    let bad = emit(
        FunctionBuilder::new(&g, "1f")
            .input("x", &x)
            .output_vector("y", &f),
    );
    assert_eq!(bad, Error::InvalidIdentifier("1f".into()));
    let kw = emit(
        FunctionBuilder::new(&g, "f")
            .input("fn", &x)
            .output_vector("y", &f),
    );
    assert_eq!(kw, Error::InvalidIdentifier("fn".into()));
    let dup = emit(
        FunctionBuilder::new(&g, "f")
            .input("x", &x)
            .output_vector("x", &f),
    );
    assert!(matches!(dup, Error::DuplicateName { .. }));
    let reserved = emit(
        FunctionBuilder::new(&g, "f")
            .input("t3", &x)
            .output_vector("y", &f),
    );
    assert!(matches!(reserved, Error::ReservedName { .. }));
    let work = emit(
        FunctionBuilder::new(&g, "f")
            .input("work", &x)
            .output_vector("y", &f),
    );
    assert!(matches!(work, Error::ReservedName { .. }));
    let not_symbol = emit(
        FunctionBuilder::new(&g, "f")
            .input("x", &f)
            .output_vector("y", &f),
    );
    assert!(matches!(not_symbol, Error::NotASymbol { .. }));
    let twice = emit(
        FunctionBuilder::new(&g, "f")
            .input("x", &x)
            .input("z", &x[..1])
            .output_vector("y", &f),
    );
    assert!(matches!(twice, Error::DuplicateSymbol { .. }));
}

/// An operator on expressions of two graphs does not panic: both graphs report
/// `MixedGraphs` at every fallible call after it (differentiation, evaluation, emission), and
/// a graph no operator mixed is unaffected.
#[test]
fn mixing_two_graphs_is_an_error_of_both() {
    let (g, h, clean) = (Graph::new(), Graph::new(), Graph::new());
    let (x, y, z) = (g.symbol("x"), h.symbol("y"), clean.symbol("z"));
    let mixed = (x + 1.0).sin() * y;
    let _ = g.select(y.gt(0.0), x, x); // a condition of another graph mixes too
    let mixed_err = |r: Result<(), Error>| matches!(r, Err(Error::MixedGraphs { .. }));
    assert!(mixed_err(g.gradient(mixed, &[x]).map(drop)));
    assert!(mixed_err(g.jacobian(&[x], &[x]).map(drop)));
    assert!(mixed_err(h.eval(&[y], &[(y, 1.0)]).map(drop)));
    assert!(mixed_err(g.op_count(&[x]).map(drop)));
    let emitted = FunctionBuilder::new(&g, "f")
        .input("x", &[x])
        .output_vector("y", &[x])
        .emit();
    assert!(mixed_err(emitted.map(drop)));
    let err = g.gradient(x, &[x]).unwrap_err();
    assert!(err.to_string().contains("two graphs"), "{err}");
    assert_eq!(clean.eval(&[z.cos()], &[(z, 0.0)]).unwrap(), [1.0]);
}
