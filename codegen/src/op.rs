//! The operation table: for every operation, its value rule, its derivative rule and its Rust
//! spelling live side by side, so constant folding, the interpreter, differentiation and
//! emission cannot drift apart.

use proc_macro2::TokenStream;
use quote::quote;

use rustc_hash::FxHashMap;

use crate::graph::{GraphData, Id};

/// A comparison used by [`Op::Select`]. Comparisons follow IEEE 754: any comparison with NaN
/// is false, so `select` takes its `else` branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Cmp {
    /// `lhs < rhs`
    Lt,
    /// `lhs <= rhs`
    Le,
    /// `lhs > rhs`
    Gt,
    /// `lhs >= rhs`
    Ge,
    /// `lhs == rhs`
    Eq,
    /// `lhs != rhs`
    Ne,
}

impl Cmp {
    /// Evaluates the comparison.
    pub fn holds(self, lhs: f64, rhs: f64) -> bool {
        match self {
            Cmp::Lt => lhs < rhs,
            Cmp::Le => lhs <= rhs,
            Cmp::Gt => lhs > rhs,
            Cmp::Ge => lhs >= rhs,
            Cmp::Eq => lhs == rhs,
            Cmp::Ne => lhs != rhs,
        }
    }

    fn tokens(self) -> TokenStream {
        match self {
            Cmp::Lt => quote!(<),
            Cmp::Le => quote!(<=),
            Cmp::Gt => quote!(>),
            Cmp::Ge => quote!(>=),
            Cmp::Eq => quote!(==),
            Cmp::Ne => quote!(!=),
        }
    }
}

/// An operation of the expression graph. Its operands are the node's children, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Op {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `-a`
    Neg,
    /// `a.powi(n)`
    Powi(i32),
    /// `a.powf(b)`
    Powf,
    /// `a.sqrt()`
    Sqrt,
    /// `a.exp()`
    Exp,
    /// `a.ln()`
    Ln,
    /// `a.sin()`
    Sin,
    /// `a.cos()`
    Cos,
    /// `a.tan()`
    Tan,
    /// `a.atan2(b)`: the angle of the point `(b, a)`, as `f64::atan2`.
    Atan2,
    /// `a.tanh()`
    Tanh,
    /// `a.abs()`
    Abs,
    /// `a.min(b)` (as `f64::min`: a NaN operand yields the other one)
    Min,
    /// `a.max(b)`
    Max,
    /// `if lhs CMP rhs { then } else { else }`, operands `[lhs, rhs, then, else]`. Its
    /// derivative is the derivative of the branch taken.
    Select(Cmp),
    /// `a.mul_add(b, c)`: `a * b + c` rounded once. Emission creates it and the next two on
    /// request ([`crate::FunctionBuilder::fused_multiply_add`]) from a product that only
    /// feeds a sum or difference.
    MulAdd,
    /// `a.mul_add(b, -c)`: `a * b - c` rounded once (one `vfmsub` on x86-64).
    MulSub,
    /// `(-a).mul_add(b, c)`: `c - a * b` rounded once (one `vfnmadd` on x86-64).
    NegMulAdd,
}

/// What kind of arithmetic an operation costs, for [`crate::OpCount`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpClass {
    /// `+` and `-`
    Add,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// unary `-`
    Neg,
    /// a math function call (`powi`, `sin`, `sqrt`, `min`, ...)
    Call,
    /// a comparison and branch
    Select,
    /// a fused multiply-add (counted as one multiplication and one addition)
    MulAdd,
}

/// The local linearisation of one node `v = op(a_0, ..)`:
/// `dv = (sum_i coef_i * da_i) / scale`. A missing coefficient is a structural zero; a
/// missing scale is 1. Forward mode applies it as written; reverse mode as its transpose,
/// `t = bar_v / scale; bar_a_i += coef_i * t`. The scale lets rules such as the quotient rule
/// share one division between all operands.
#[derive(Clone, Copy, Debug, Default)]
pub struct Partials {
    /// `d v / d a_i` times `scale`, per operand.
    pub coefs: [Option<Id>; 4],
    /// The common divisor of all coefficients.
    pub scale: Option<Id>,
}

impl Op {
    /// Number of operands.
    pub fn arity(self) -> usize {
        match self {
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Powf | Op::Atan2 | Op::Min | Op::Max => 2,
            Op::Select(_) => 4,
            Op::MulAdd | Op::MulSub | Op::NegMulAdd => 3,
            _ => 1,
        }
    }

    /// Whether swapping the two operands leaves the value unchanged (used to order them
    /// canonically, so `a + b` and `b + a` are one node).
    pub fn is_commutative(self) -> bool {
        matches!(self, Op::Add | Op::Mul | Op::Min | Op::Max)
    }

    /// The cost class of the operation.
    pub fn class(self) -> OpClass {
        match self {
            Op::Add | Op::Sub => OpClass::Add,
            Op::Mul => OpClass::Mul,
            Op::Div => OpClass::Div,
            Op::Neg => OpClass::Neg,
            Op::Select(_) => OpClass::Select,
            Op::MulAdd | Op::MulSub | Op::NegMulAdd => OpClass::MulAdd,
            _ => OpClass::Call,
        }
    }

    /// The value rule.
    pub fn eval(self, a: &[f64]) -> f64 {
        match self {
            Op::Add => a[0] + a[1],
            Op::Sub => a[0] - a[1],
            Op::Mul => a[0] * a[1],
            Op::Div => a[0] / a[1],
            Op::Neg => -a[0],
            Op::Powi(n) => a[0].powi(n),
            Op::Powf => a[0].powf(a[1]),
            Op::Sqrt => a[0].sqrt(),
            Op::Exp => a[0].exp(),
            Op::Ln => a[0].ln(),
            Op::Sin => a[0].sin(),
            Op::Cos => a[0].cos(),
            Op::Tan => a[0].tan(),
            Op::Atan2 => a[0].atan2(a[1]),
            Op::Tanh => a[0].tanh(),
            Op::MulAdd => a[0].mul_add(a[1], a[2]),
            Op::MulSub => a[0].mul_add(a[1], -a[2]),
            Op::NegMulAdd => (-a[0]).mul_add(a[1], a[2]),
            Op::Abs => a[0].abs(),
            Op::Min => a[0].min(a[1]),
            Op::Max => a[0].max(a[1]),
            Op::Select(cmp) => {
                if cmp.holds(a[0], a[1]) {
                    a[2]
                } else {
                    a[3]
                }
            }
        }
    }

    /// The derivative rule: the partials of node `v = op(args)`, built as new nodes of `g`.
    pub(crate) fn partials(self, g: &mut GraphData, v: Id, args: &[Id]) -> Partials {
        let one = g.constant(1.0);
        let mut p = Partials::default();
        match self {
            Op::Add => p.coefs[..2].copy_from_slice(&[Some(one), Some(one)]),
            Op::Sub => p.coefs[..2].copy_from_slice(&[Some(one), Some(g.constant(-1.0))]),
            Op::Mul => p.coefs[..2].copy_from_slice(&[Some(args[1]), Some(args[0])]),
            // d(a/b) = (da - v db) / b
            Op::Div => {
                let minus_v = g.make(Op::Neg, &[v]);
                p.coefs[..2].copy_from_slice(&[Some(one), Some(minus_v)]);
                p.scale = Some(args[1]);
            }
            Op::Neg => p.coefs[0] = Some(g.constant(-1.0)),
            // a^0 = 1 for every a: a structural zero (0 * a^-1 would be NaN at a = 0)
            Op::Powi(0) => {}
            Op::Powi(n) => {
                let k = g.constant(f64::from(n));
                let pow = match n.checked_sub(1) {
                    Some(m) => g.make(Op::Powi(m), &[args[0]]),
                    // n = i32::MIN: the exponent n - 1 only exists as a float
                    None => {
                        let e = g.constant(f64::from(n) - 1.0);
                        g.make(Op::Powf, &[args[0], e])
                    }
                };
                p.coefs[0] = Some(g.make(Op::Mul, &[k, pow]));
            }
            // d(a^b) = b a^(b-1) da + ln(a) v db
            Op::Powf => {
                let b_minus_1 = {
                    let m1 = g.constant(-1.0);
                    g.make(Op::Add, &[args[1], m1])
                };
                let pow = g.make(Op::Powf, &[args[0], b_minus_1]);
                p.coefs[0] = Some(g.make(Op::Mul, &[args[1], pow]));
                let ln = g.make(Op::Ln, &[args[0]]);
                p.coefs[1] = Some(g.make(Op::Mul, &[ln, v]));
            }
            // d sqrt(a) = 0.5 da / sqrt(a)
            Op::Sqrt => {
                p.coefs[0] = Some(g.constant(0.5));
                p.scale = Some(v);
            }
            Op::Exp => p.coefs[0] = Some(v),
            Op::Ln => {
                p.coefs[0] = Some(one);
                p.scale = Some(args[0]);
            }
            Op::Sin => p.coefs[0] = Some(g.make(Op::Cos, &[args[0]])),
            Op::Cos => {
                let s = g.make(Op::Sin, &[args[0]]);
                p.coefs[0] = Some(g.make(Op::Neg, &[s]));
            }
            // d tan(a) = (1 + v^2) da
            Op::Tan => {
                let sq = g.make(Op::Powi(2), &[v]);
                p.coefs[0] = Some(g.make(Op::Add, &[one, sq]));
            }
            // d tanh(a) = (1 - v^2) da
            Op::Tanh => {
                let sq = g.make(Op::Powi(2), &[v]);
                p.coefs[0] = Some(g.make(Op::Sub, &[one, sq]));
            }
            // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)
            Op::Atan2 => {
                let (y, x) = (args[0], args[1]);
                let y2 = g.make(Op::Powi(2), &[y]);
                let x2 = g.make(Op::Powi(2), &[x]);
                p.coefs[0] = Some(x);
                p.coefs[1] = Some(g.make(Op::Neg, &[y]));
                p.scale = Some(g.make(Op::Add, &[x2, y2]));
            }
            // The derivative of the branch taken; at a kink, the left-closed side.
            Op::Abs => {
                let zero = g.constant(0.0);
                let m1 = g.constant(-1.0);
                p.coefs[0] = Some(g.make(Op::Select(Cmp::Lt), &[args[0], zero, m1, one]));
            }
            Op::Min | Op::Max => {
                let cmp = if self == Op::Min { Cmp::Le } else { Cmp::Ge };
                let zero = g.constant(0.0);
                let (a, b) = (args[0], args[1]);
                p.coefs[0] = Some(g.make(Op::Select(cmp), &[a, b, one, zero]));
                p.coefs[1] = Some(g.make(Op::Select(cmp), &[a, b, zero, one]));
            }
            Op::MulAdd | Op::MulSub | Op::NegMulAdd => {
                let (b, a) = (args[1], args[0]);
                let (da, db, dc) = match self {
                    Op::MulAdd => (b, a, one),
                    Op::MulSub => (b, a, g.constant(-1.0)),
                    _ => (g.make(Op::Neg, &[b]), g.make(Op::Neg, &[a]), one),
                };
                p.coefs[..3].copy_from_slice(&[Some(da), Some(db), Some(dc)]);
            }
            Op::Select(cmp) => {
                let zero = g.constant(0.0);
                let (l, r) = (args[0], args[1]);
                p.coefs[2] = Some(g.make(Op::Select(cmp), &[l, r, one, zero]));
                p.coefs[3] = Some(g.make(Op::Select(cmp), &[l, r, zero, one]));
            }
        }
        p
    }

    /// The Rust spelling of the operation applied to already-emitted operands. Operands are
    /// identifiers, array elements or parenthesised literals, so no precedence is needed here.
    /// With `libm`, the path of the `libm` crate, math functions are calls into it instead of
    /// `f64` methods (which need `std`).
    pub(crate) fn emit(self, a: &[TokenStream], libm: Option<&TokenStream>) -> TokenStream {
        let (x, y) = (&a[0], a.get(1));
        if let Some(m) = libm
            && let Some(call) = self.emit_libm(m, a)
        {
            return call;
        }
        match self {
            Op::Add => quote!(#x + #y),
            Op::Sub => quote!(#x - #y),
            Op::Mul => quote!(#x * #y),
            Op::Div => quote!(#x / #y),
            Op::Neg => quote!(-#x),
            Op::Powi(n) => {
                let n = proc_macro2::Literal::i32_unsuffixed(n);
                quote!(#x.powi(#n))
            }
            Op::Powf => quote!(#x.powf(#y)),
            Op::Sqrt => quote!(#x.sqrt()),
            Op::Exp => quote!(#x.exp()),
            Op::Ln => quote!(#x.ln()),
            Op::Sin => quote!(#x.sin()),
            Op::Cos => quote!(#x.cos()),
            Op::Tan => quote!(#x.tan()),
            Op::Atan2 => quote!(#x.atan2(#y)),
            Op::Tanh => quote!(#x.tanh()),
            Op::Abs => quote!(#x.abs()),
            Op::Min => quote!(#x.min(#y)),
            Op::Max => quote!(#x.max(#y)),
            Op::MulAdd => {
                let c = &a[2];
                quote!(#x.mul_add(#y, #c))
            }
            Op::MulSub => {
                let c = &a[2];
                quote!(#x.mul_add(#y, -#c))
            }
            Op::NegMulAdd => {
                let c = &a[2];
                quote!((-#x).mul_add(#y, #c))
            }
            Op::Select(cmp) => {
                let c = cmp.tokens();
                let (t, e) = (&a[2], &a[3]);
                quote!(if #x #c #y { #t } else { #e })
            }
        }
    }

    /// The `libm` spelling of a math function (`None` for operators and `select`).
    fn emit_libm(self, m: &TokenStream, a: &[TokenStream]) -> Option<TokenStream> {
        let (x, y) = (&a[0], a.get(1));
        Some(match self {
            Op::Sqrt => quote!(#m::sqrt(#x)),
            Op::Exp => quote!(#m::exp(#x)),
            Op::Ln => quote!(#m::log(#x)),
            Op::Sin => quote!(#m::sin(#x)),
            Op::Cos => quote!(#m::cos(#x)),
            Op::Tan => quote!(#m::tan(#x)),
            Op::Tanh => quote!(#m::tanh(#x)),
            Op::Atan2 => quote!(#m::atan2(#x, #y)),
            Op::Abs => quote!(#m::fabs(#x)),
            Op::Min => quote!(#m::fmin(#x, #y)),
            Op::Max => quote!(#m::fmax(#x, #y)),
            Op::Powf => quote!(#m::pow(#x, #y)),
            Op::MulAdd | Op::MulSub | Op::NegMulAdd => {
                let (y, z) = (&a[1], &a[2]);
                match self {
                    Op::MulAdd => quote!(#m::fma(#x, #y, #z)),
                    Op::MulSub => quote!(#m::fma(#x, #y, -#z)),
                    _ => quote!(#m::fma(-#x, #y, #z)),
                }
            }
            Op::Powi(n) if n.unsigned_abs() <= 16 => {
                let p = power_chain(x, n.unsigned_abs());
                if n < 0 { quote!(1.0 / (#p)) } else { p }
            }
            Op::Powi(n) => {
                let n = proc_macro2::Literal::f64_unsuffixed(f64::from(n));
                quote!(#m::pow(#x, #n))
            }
            _ => return None,
        })
    }
}

/// `x^n` by repeated squaring, as `f64::powi` expands it: `x^5 = (x^2)^2 x`.
fn power_chain(x: &TokenStream, n: u32) -> TokenStream {
    match n {
        0 => quote!(1.0),
        1 => x.clone(),
        _ if n.is_multiple_of(2) => {
            let half = power_chain(x, n / 2);
            quote!({
                let s = #half;
                s * s
            })
        }
        _ => {
            let rest = power_chain(x, n - 1);
            quote!(#rest * #x)
        }
    }
}

/// Local partials, computed on first use: every sweep over a node needs the same ones. The
/// order of insertion is kept, so that entries made after a [`GraphData::checkpoint`] can be
/// forgotten with the nodes they name.
#[derive(Default)]
pub(crate) struct PartialsCache {
    partials: FxHashMap<Id, Partials>,
    inserted: Vec<Id>,
}

impl PartialsCache {
    pub(crate) fn get(&mut self, g: &mut GraphData, v: Id, op: Op, args: &[Id]) -> Partials {
        if let Some(p) = self.partials.get(&v) {
            return *p;
        }
        let p = op.partials(g, v, args);
        self.partials.insert(v, p);
        self.inserted.push(v);
        p
    }

    /// How many entries the cache holds, to return to with [`PartialsCache::rollback`].
    pub(crate) fn mark(&self) -> usize {
        self.inserted.len()
    }

    /// Forgets the entries made since `mark`.
    pub(crate) fn rollback(&mut self, mark: usize) {
        for v in self.inserted.drain(mark..) {
            self.partials.remove(&v);
        }
    }
}
