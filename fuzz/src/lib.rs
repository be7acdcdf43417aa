//! Random `#[costate::model]` declarations, valid by construction, and mutations of them, as
//! source text: the generator behind the macro's fuzzing (`model-dsl`'s `fuzz` tests run
//! each through the expansion as a library, no rustc per case) and behind the batch of random
//! models `tests/build.rs` compiles, whose emitted derivatives are checked against
//! differences of their plain functions.
//!
//! A declaration covers the grammar: state, control and parameter structs with scalar and
//! array fields and `#[default]`s, `const`s of both kinds, helper fns, `let` / `let mut`,
//! compound assignment, unrolled `for` loops, `if` selects on a comparison, the f64 methods,
//! struct literals; continuous dynamics with each integrator and each derivatives mode,
//! discrete dynamics, the Lagrangian form, the control-affine form with a basis; stage and
//! terminal costs with and without `#[cost_inputs]`. Expressions stay smooth and finite on
//! `[-2, 2]` in every coordinate (divisions by `1 + e^2`, square roots of `1 + e^2`,
//! exponentials of bounded arguments), so that central differences of the plain functions
//! are a fair reference away from the kinks of `abs`, `min`, `max` and selects.

use std::borrow::Cow;
use std::fmt::Write;

/// A seeded SplitMix64 stream: every declaration is reproducible from its seed.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x6a09_e667_f3bc_c909)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// One of `items`.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Which form of model a declaration takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// `#[dynamics(continuous, ..)]`: a state derivative and an integrator.
    Continuous,
    /// `#[dynamics(discrete)]`: the step itself.
    Discrete,
    /// `#[kinetic_energy]`, `#[potential_energy]`, `#[dynamics(lagrangian, ..)]`.
    Lagrangian,
    /// `#[drift]`, `#[input_gain]`, `#[state_cost]` and a `#[basis]`.
    ControlAffine,
}

/// A generated declaration: the module's source (without the `#[costate::model]` attribute)
/// and what a caller needs to drive it.
#[derive(Debug, Clone)]
pub struct Declaration {
    /// The module name.
    pub name: String,
    /// `pub mod name { .. }`.
    pub source: String,
    /// Its form.
    pub form: Form,
    /// State and control sizes.
    pub nx: usize,
    /// Number of controls.
    pub nu: usize,
    /// Whether it has `#[params]` (`Params`, which the model type `Model` then is).
    pub params: bool,
    /// The stage and terminal cost types, if declared (`Form::ControlAffine` has none).
    pub costs: Option<(String, String)>,
}

/// A scalar a body may read: how to spell it.
#[derive(Debug, Clone)]
struct Leaf(String);

/// Builds one body's expressions over its leaves.
struct Body<'r> {
    rng: &'r mut Rng,
    leaves: Vec<Leaf>,
    helper: Option<&'static str>,
}

impl Body<'_> {
    fn leaf(&mut self) -> String {
        if self.rng.chance(0.15) {
            let v = self.rng.uniform(-2.0, 2.0);
            return float(v);
        }
        let i = self.rng.below(self.leaves.len());
        self.leaves[i].0.clone()
    }

    /// A random expression of at most `depth` levels, finite on the generator's box.
    fn expr(&mut self, depth: u32) -> String {
        if depth == 0 || self.rng.chance(0.25) {
            return self.leaf();
        }
        let d = depth - 1;
        match self.rng.below(17) {
            0..=2 => format!("({} + {})", self.expr(d), self.expr(d)),
            3 => format!("({} - {})", self.expr(d), self.expr(d)),
            4 | 5 => format!("({} * {})", self.expr(d), self.expr(d)),
            6 => format!("({} / (1.0 + {}.powi(2)))", self.expr(d), self.expr(d)),
            7 => format!("(-{})", self.expr(d)),
            8 => {
                let m = self.rng.pick(&["sin", "cos", "tanh", "atan"]);
                format!("{}.{m}()", self.paren(d))
            }
            9 => format!("{}.sin().exp()", self.paren(d)),
            10 => format!("(1.0 + {}.powi(2)).sqrt()", self.paren(d)),
            11 => {
                let n = self.rng.pick(&[2, 3]);
                format!("{}.powi({n})", self.paren(d))
            }
            12 => {
                let m = self.rng.pick(&["min", "max", "atan2", "hypot"]);
                format!("{}.{m}({})", self.paren(d), self.expr(d))
            }
            13 => format!("{}.abs()", self.paren(d)),
            14 => {
                let cmp = self.rng.pick(&["<", "<=", ">", ">="]);
                format!(
                    "(if {} {cmp} {} {{ {} }} else {{ {} }})",
                    self.expr(d),
                    self.expr(d),
                    self.expr(d),
                    self.expr(d)
                )
            }
            15 if self.helper.is_some() => {
                let h = self.helper.unwrap_or_default();
                format!("{h}({}, {})", self.expr(d), self.expr(d))
            }
            _ => format!(
                "{}.mul_add({}, {})",
                self.paren(d),
                self.expr(d),
                self.expr(d)
            ),
        }
    }

    /// An expression as the receiver of a method call: parenthesised where needed, and never a
    /// bare literal (rustc cannot tell which float type `0.5.sin()` is).
    fn paren(&mut self, depth: u32) -> String {
        let e = self.expr(depth);
        if e.parse::<f64>().is_ok() {
            format!("({e} * K)")
        } else if e.starts_with('(') || !e.contains(' ') && !e.starts_with('-') {
            e
        } else {
            format!("({e})")
        }
    }

    /// `let` bindings (one a `let mut` accumulated by a loop over an array when there is one),
    /// which become leaves of what follows; then the statements' text.
    fn lets(&mut self, count: usize, arrays: &[(String, usize)], depth: u32) -> String {
        let mut out = String::new();
        for k in 0..count {
            let name = format!("t{k}");
            let e = self.expr(depth);
            if k == 0
                && let Some((array, n)) = arrays.first()
                && self.rng.chance(0.6)
            {
                let term = self.expr(depth.min(2));
                let _ = writeln!(
                    out,
                    "        let mut {name} = {e};\n        for i in 0..{n} {{\n            {name} += {array}[i] * {term};\n        }}"
                );
            } else {
                let _ = writeln!(out, "        let {name}: f64 = {e};");
            }
            self.leaves.push(Leaf(name));
        }
        out
    }
}

fn float(v: f64) -> String {
    let s = format!("{v:.3}");
    if s.contains('.') { s } else { format!("{s}.0") }
}

/// A struct's fields: `count` scalars, and an array of `array` entries if `Some`.
fn fields(prefix: &str, count: usize, array: Option<usize>) -> Vec<(String, Option<usize>)> {
    let mut f: Vec<_> = (0..count).map(|i| (format!("{prefix}{i}"), None)).collect();
    if let Some(n) = array {
        f.push((format!("{prefix}s"), Some(n)));
    }
    f
}

fn struct_decl(
    out: &mut String,
    role: &str,
    name: &str,
    fields: &[(String, Option<usize>)],
    defaults: Option<&mut Rng>,
) {
    let _ = writeln!(
        out,
        "    /// The {role}.\n    #[{role}]\n    pub struct {name} {{"
    );
    let mut rng = defaults;
    for (f, len) in fields {
        let _ = writeln!(out, "        /// Field `{f}`.");
        if let Some(rng) = rng.as_deref_mut() {
            match len {
                None => {
                    let _ = writeln!(out, "        #[default = {}]", float(rng.uniform(0.5, 2.0)));
                }
                Some(n) => {
                    let d: Vec<_> = (0..*n).map(|_| float(rng.uniform(0.5, 2.0))).collect();
                    let _ = writeln!(out, "        #[default = [{}]]", d.join(", "));
                }
            }
        }
        match len {
            None => {
                let _ = writeln!(out, "        pub {f}: f64,");
            }
            Some(n) => {
                let _ = writeln!(out, "        pub {f}: [f64; {n}],");
            }
        }
    }
    let _ = writeln!(out, "    }}\n");
}

/// The leaves `var.field` (and `var.array[i]`) of a struct's fields.
fn leaves_of(var: &str, fields: &[(String, Option<usize>)]) -> Vec<Leaf> {
    let mut out = Vec::new();
    for (f, len) in fields {
        match len {
            None => out.push(Leaf(format!("{var}.{f}"))),
            Some(n) => out.extend((0..*n).map(|i| Leaf(format!("{var}.{f}[{i}]")))),
        }
    }
    out
}

/// A struct literal assigning each field an expression; with `near = Some(var)`, each entry is
/// `var.field + 0.1 e` instead of `e` (a discrete step that stays near its state).
fn literal(
    b: &mut Body<'_>,
    name: &str,
    fields: &[(String, Option<usize>)],
    depth: u32,
    near: Option<&str>,
) -> String {
    let entry = |b: &mut Body<'_>, at: String| match near {
        Some(var) => format!("{var}.{at} + 0.1 * {}", b.paren(depth)),
        None => b.expr(depth),
    };
    let mut parts = Vec::new();
    for (f, len) in fields {
        match len {
            None => {
                let e = entry(b, f.clone());
                parts.push(format!("{f}: {e}"))
            }
            Some(n) => {
                let es: Vec<_> = (0..*n).map(|i| entry(b, format!("{f}[{i}]"))).collect();
                parts.push(format!("{f}: [{}]", es.join(", ")))
            }
        }
    }
    format!("{name} {{ {} }}", parts.join(", "))
}

/// A valid declaration from `seed`, as module `name`.
pub fn declaration(seed: u64, name: &str) -> Declaration {
    let mut rng = Rng::new(seed);
    let form = *rng.pick(&[
        Form::Continuous,
        Form::Continuous,
        Form::Discrete,
        Form::Lagrangian,
        Form::ControlAffine,
    ]);
    let depth = 1 + rng.below(3) as u32;
    let nu = 1 + rng.below(2);
    let (x_fields, nx) = if form == Form::Lagrangian {
        let n = 1 + rng.below(2);
        (
            vec![("q".to_string(), Some(n)), ("qd".to_string(), Some(n))],
            2 * n,
        )
    } else {
        let scalars = 1 + rng.below(3);
        let array = rng.chance(0.4).then(|| 2 + rng.below(2));
        let f = fields("x", scalars, array);
        let n = scalars + array.unwrap_or(0);
        (f, n)
    };
    let u_fields = if rng.chance(0.3) && nu == 2 {
        vec![("us".to_string(), Some(2))]
    } else {
        fields("u", nu, None)
    };
    let params = form != Form::ControlAffine && rng.chance(0.5);
    let p_fields = fields("k", 1 + rng.below(2), rng.chance(0.3).then_some(2));
    let cost_inputs = form != Form::ControlAffine && rng.chance(0.3);

    let mut s = String::new();
    let _ = writeln!(s, "pub mod {name} {{");
    struct_decl(&mut s, "state", "State", &x_fields, None);
    struct_decl(&mut s, "control", "Control", &u_fields, None);
    if params {
        struct_decl(&mut s, "params", "Params", &p_fields, Some(&mut rng));
    }
    if cost_inputs {
        let w = fields("w", 1, None);
        struct_decl(&mut s, "cost_inputs", "Weights", &w, Some(&mut rng));
    }
    let k = float(rng.uniform(0.2, 1.5));
    let _ = writeln!(
        s,
        "    /// A gain.\n    pub const K: f64 = {k};\n    /// A length.\n    pub const N: usize = 2;\n"
    );
    let helper = rng.chance(0.5).then_some("blend");
    if helper.is_some() {
        let mut b = Body {
            rng: &mut rng,
            leaves: vec![Leaf("a".into()), Leaf("b".into()), Leaf("K".into())],
            helper: None,
        };
        let e = b.expr(2);
        let _ = writeln!(
            s,
            "    /// A helper, inlined where it is called.\n    pub fn blend(a: f64, b: f64) -> f64 {{\n        {e}\n    }}\n"
        );
    }
    let x_leaves = leaves_of("x", &x_fields);
    let u_leaves = leaves_of("u", &u_fields);
    let p_leaves = if params {
        leaves_of("p", &p_fields)
    } else {
        Vec::new()
    };
    let p_arg = if params { ", p: &Params" } else { "" };
    let arrays: Vec<(String, usize)> = x_fields
        .iter()
        .filter_map(|(f, n)| n.map(|n| (format!("x.{f}"), n)))
        .collect();
    // what a body reads: the state, the control if it takes one, the params if it takes them
    let all = |with_u: bool, with_p: bool| {
        let mut l = x_leaves.clone();
        if with_u {
            l.extend(u_leaves.iter().cloned());
        }
        if with_p {
            l.extend(p_leaves.iter().cloned());
        }
        l.push(Leaf("K".into()));
        l
    };
    match form {
        Form::Continuous | Form::Discrete => {
            let attr = if form == Form::Discrete {
                "discrete".to_string()
            } else {
                // semi-implicit Euler steps positions, then velocities: an even state
                let integrators: &[&str] = if nx % 2 == 0 {
                    &["rk4", "euler", "semi_implicit_euler"]
                } else {
                    &["rk4", "euler"]
                };
                let integrator = rng.pick(integrators);
                let dt = float(rng.uniform(0.01, 0.1));
                let mode = rng.pick(&["", ", derivatives = stages", ", derivatives = unrolled"]);
                format!("continuous, integrator = {integrator}, dt = {dt}{mode}")
            };
            let mut b = Body {
                rng: &mut rng,
                leaves: all(true, true),
                helper,
            };
            let count = b.rng.below(3);
            let lets = b.lets(count, &arrays, depth);
            // a discrete step stays near its state, so that rollouts of it stay finite
            let near = (form == Form::Discrete).then_some("x");
            let body = literal(&mut b, "State", &x_fields, depth, near);
            let _ = writeln!(
                s,
                "    /// The dynamics.\n    #[dynamics({attr})]\n    pub fn f(x: &State, u: &Control{p_arg}) -> State {{\n{lets}        {body}\n    }}\n"
            );
        }
        Form::Lagrangian => {
            let n = nx / 2;
            let mut b = Body {
                rng: &mut rng,
                leaves: (0..n).map(|i| Leaf(format!("x.q[{i}]"))).collect(),
                helper: None,
            };
            b.leaves.extend(p_leaves.iter().cloned());
            // T = sum_i (a_i + g_i(q)^2) qd_i^2 / 2 with a_i > 0: positive definite
            let terms: Vec<_> = (0..n)
                .map(|i| {
                    let a = float(b.rng.uniform(0.5, 2.0));
                    format!(
                        "0.5 * ({a} + {}.powi(2)) * x.qd[{i}].powi(2)",
                        b.paren(depth.min(2))
                    )
                })
                .collect();
            let v = b.expr(depth);
            let _ = writeln!(
                s,
                "    /// The kinetic energy.\n    #[kinetic_energy]\n    pub fn t(x: &State{p_arg}) -> f64 {{\n        {}\n    }}\n",
                terms.join(" + ")
            );
            let _ = writeln!(
                s,
                "    /// The potential energy.\n    #[potential_energy]\n    pub fn v(x: &State{p_arg}) -> f64 {{\n        {v}\n    }}\n"
            );
            let mut b = Body {
                rng: &mut rng,
                leaves: all(true, true),
                helper,
            };
            let q: Vec<_> = (0..n)
                .map(|i| {
                    let u = &u_leaves[i % u_leaves.len()].0;
                    format!("{u} - 0.1 * x.qd[{i}] + 0.1 * {}", b.expr(depth.min(2)))
                })
                .collect();
            let integrator = b.rng.pick(&["rk4", "euler", "semi_implicit_euler"]);
            let _ = writeln!(
                s,
                "    /// The generalised forces.\n    #[dynamics(lagrangian, integrator = {integrator}, dt = 0.02)]\n    pub fn forces(x: &State, u: &Control{p_arg}) -> [f64; {n}] {{\n        [{}]\n    }}\n",
                q.join(", ")
            );
        }
        Form::ControlAffine => {
            let mut b = Body {
                rng: &mut rng,
                leaves: all(false, false),
                helper,
            };
            let count = b.rng.below(2);
            let lets = b.lets(count, &arrays, depth);
            let drift = literal(&mut b, "State", &x_fields, depth, None);
            // the drift's `let`s are not in scope in the other fns
            let mut b = Body {
                rng: &mut rng,
                leaves: all(false, false),
                helper,
            };
            let rows: Vec<_> = (0..nx)
                .map(|_| {
                    let row: Vec<_> = (0..nu).map(|_| b.expr(depth.min(2))).collect();
                    format!("[{}]", row.join(", "))
                })
                .collect();
            let q = b.expr(depth);
            let basis: Vec<_> = (0..2 + b.rng.below(3))
                .map(|_| b.expr(depth.min(2)))
                .collect();
            let _ = writeln!(
                s,
                "    /// The drift.\n    #[drift]\n    pub fn f(x: &State) -> State {{\n{lets}        {drift}\n    }}\n\n    /// The input gain.\n    #[input_gain]\n    pub fn g(x: &State) -> [[f64; {nu}]; {nx}] {{\n        [{}]\n    }}\n\n    /// The state cost.\n    #[state_cost]\n    pub fn q(x: &State) -> f64 {{\n        1.0 + {q}.powi(2)\n    }}\n\n    /// A basis.\n    #[basis]\n    pub fn phi(x: &State) -> [f64; {}] {{\n        [{}]\n    }}",
                rows.join(", "),
                basis.len(),
                basis.join(", ")
            );
        }
    }
    let costs = (form != Form::ControlAffine).then(|| {
        let c_arg = if cost_inputs { ", c: &Weights" } else { "" };
        let weight = if cost_inputs { "c.w0 * " } else { "" };
        let mut b = Body {
            rng: &mut rng,
            leaves: all(true, false),
            helper,
        };
        let l = b.expr(depth);
        let _ = writeln!(
            s,
            "    /// The stage cost.\n    #[stage_cost]\n    pub fn running(x: &State, u: &Control{c_arg}) -> f64 {{\n        {weight}{l}.powi(2) + 0.1 * ({})\n    }}\n",
            u_leaves.iter().map(|u| format!("{}.powi(2)", u.0)).collect::<Vec<_>>().join(" + ")
        );
        let mut b = Body {
            rng: &mut rng,
            leaves: all(false, false),
            helper,
        };
        let lf = b.expr(depth);
        let _ = writeln!(
            s,
            "    /// The terminal cost.\n    #[terminal_cost]\n    pub fn terminal(x: &State{c_arg}) -> f64 {{\n        {weight}{lf}.powi(2)\n    }}"
        );
        // named after their fns, with or without `#[cost_inputs]`
        ("Running".to_string(), "Terminal".to_string())
    });
    let _ = writeln!(s, "}}");
    Declaration {
        name: name.to_string(),
        source: s,
        form,
        nx,
        nu,
        params,
        costs,
    }
}

/// A lexeme of the source, for mutations.
fn lex(source: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = source;
    while let Some(c) = rest.chars().next() {
        let len = if c.is_alphanumeric() || c == '_' {
            rest.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.'))
                .map(|n| {
                    // `1.5` is one lexeme, `x.p` three
                    if rest.as_bytes()[0].is_ascii_digit() {
                        n
                    } else {
                        rest[..n].find('.').unwrap_or(n)
                    }
                })
                .unwrap_or(rest.len())
                .max(1)
        } else if c.is_whitespace() {
            rest.find(|c: char| !c.is_whitespace())
                .unwrap_or(rest.len())
        } else {
            c.len_utf8()
        };
        out.push(&rest[..len]);
        rest = &rest[len..];
    }
    out
}

/// Replacements a mutation draws from: misspelt attributes and keys, wrong types, literals
/// the grammar refuses, names the model does not declare, stray punctuation.
const POOL: &[&str] = &[
    "stage_cots",
    "dynamcs",
    "terminal",
    "state",
    "control",
    "params",
    "continuous",
    "discrete",
    "lagrangian",
    "rk5",
    "integrator",
    "dt",
    "derivatives",
    "stages",
    "unrolled",
    "f32",
    "i32",
    "usize",
    "f64",
    "State",
    "Control",
    "Params",
    "Model",
    "x",
    "u",
    "p",
    "q",
    "qd",
    "self",
    "mut",
    "let",
    "for",
    "in",
    "if",
    "else",
    "match",
    "loop",
    "while",
    "return",
    "fn",
    "pub",
    "const",
    "struct",
    "mod",
    "use",
    "sin",
    "cbrt",
    "powi",
    "powf",
    "sqrt",
    "nope",
    "K",
    "N",
    "2",
    "0",
    "-1.0",
    "0.0",
    "1e400",
    "-0.05",
    "3",
    "\"s\"",
    "'c'",
    "true",
    "+",
    "-",
    "*",
    "/",
    "%",
    "&",
    "&&",
    "||",
    "!",
    "==",
    "<",
    ">",
    "=",
    ",",
    ";",
    ":",
    "::",
    ".",
    "..",
    "#",
    "?",
    "[",
    "]",
    "(",
    ")",
    "{",
    "}",
    "[0.0; 2]",
    "x.nope",
    "u.f",
    "p.m",
    "t",
    "1",
    "[f64; 2]",
    "#[default = 1.0]",
    "#[state]",
    "#[stage_cost]",
    "#[dynamics(discrete)]",
];

/// The mutations of one source: it is split into lexemes once, not at every mutation (the
/// split and the copies were a sixth of a fuzzing case's time).
pub struct Mutator<'a> {
    lexemes: Vec<Cow<'a, str>>,
    /// The lexemes a mutation edits: not whitespace, not doc comments.
    meaningful: Vec<usize>,
}

impl<'a> Mutator<'a> {
    /// The mutations of `source`.
    pub fn new(source: &'a str) -> Self {
        let lexemes: Vec<Cow<'a, str>> = lex(source).into_iter().map(Cow::Borrowed).collect();
        let meaningful = (0..lexemes.len())
            .filter(|&i| !lexemes[i].trim().is_empty() && !lexemes[i].starts_with("///"))
            .collect();
        Self {
            lexemes,
            meaningful,
        }
    }

    /// The source with 1 to 3 random edits: a lexeme deleted, duplicated, swapped with
    /// another, or replaced by one of a pool of misspelt attributes, wrong types and stray
    /// tokens, or by another lexeme of the source.
    pub fn mutate(&self, rng: &mut Rng) -> String {
        let (mut lexemes, meaningful) = (self.lexemes.clone(), &self.meaningful);
        for _ in 0..1 + rng.below(3) {
            if meaningful.is_empty() {
                break;
            }
            let i = *rng.pick(meaningful);
            match rng.below(5) {
                0 => lexemes[i] = Cow::Borrowed(""),
                1 => lexemes[i] = Cow::Owned(lexemes[i].repeat(2)),
                2 => {
                    let j = *rng.pick(meaningful);
                    lexemes.swap(i, j);
                }
                3 => lexemes[i] = Cow::Owned(format!(" {} ", rng.pick(POOL))),
                _ => {
                    let j = *rng.pick(meaningful);
                    lexemes[i] = lexemes[j].clone();
                }
            }
        }
        lexemes.concat()
    }
}

/// `source` with 1 to 3 random edits ([`Mutator::mutate`]).
pub fn mutate(rng: &mut Rng, source: &str) -> String {
    Mutator::new(source).mutate(rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_are_reproducible_and_cover_every_form() {
        let mut forms = Vec::new();
        for seed in 0..200 {
            let d = declaration(seed, "m");
            assert_eq!(d.source, declaration(seed, "m").source);
            assert!(d.source.starts_with("pub mod m {") && d.source.trim_end().ends_with('}'));
            if !forms.contains(&d.form) {
                forms.push(d.form);
            }
        }
        assert_eq!(forms.len(), 4, "{forms:?}");
    }

    #[test]
    fn lexemes_rejoin_to_the_source() {
        let d = declaration(7, "m");
        assert_eq!(lex(&d.source).concat(), d.source);
        assert!(lex("x.p + 1.5").contains(&"1.5"));
        assert!(lex("x.p + 1.5").contains(&"p"));
    }

    #[test]
    fn mutations_change_the_source() {
        let d = declaration(3, "m");
        let mut rng = Rng::new(1);
        let changed = (0..100)
            .filter(|_| mutate(&mut rng, &d.source) != d.source)
            .count();
        assert!(changed > 80, "{changed} of 100 mutations changed something");
    }
}
