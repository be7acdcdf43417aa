/// The control-affine benchmark of Vamvoudakis & Lewis 2010 (Automatica 46, "Online
/// actor-critic algorithm ...", example 2, after Nevistic & Primbs 1996), with `Q(x) = x'x`:
///
/// `x1' = -x1 + x2`, `x2' = -x1/2 - x2 (1 - (cos 2x1 + 2)^2) / 2 + (cos 2x1 + 2) u`,
///
/// declared through the macro for `hjb`: `Model` implements `hjb::ControlAffine` (the same
/// system as the hand-written `costate::hjb::systems::VamvoudakisLewis`) and
/// `hjb::ControlAffineJacobians`, and `Monomials` is the value-function basis of all 12
/// monomials of degree 2 to 4 (the order of `costate::hjb::basis::Monomials::<2>::new(2, 4)`)
/// with its exact gradient. With `R = 1` the optimal value is `V* = x1^2 / 2 + x2^2`.
#[costate::model]
pub mod vamvoudakis_lewis {
    /// The two states.
    #[state]
    pub struct State {
        /// First state.
        pub x1: f64,
        /// Second state, the one the input drives.
        pub x2: f64,
    }

    /// The input.
    #[control]
    pub struct Control {
        /// Input.
        pub u: f64,
    }

    /// The drift `f(x)`.
    #[drift]
    pub fn f(x: &State) -> State {
        let c = (2.0 * x.x1).cos() + 2.0;
        State {
            x1: -x.x1 + x.x2,
            x2: -0.5 * x.x1 - 0.5 * x.x2 * (1.0 - c * c),
        }
    }

    /// The input gain `g(x) = (0, cos 2x1 + 2)'`.
    #[input_gain]
    pub fn g(x: &State) -> [[f64; 1]; 2] {
        [[0.0], [(2.0 * x.x1).cos() + 2.0]]
    }

    /// `Q(x) = x'x`.
    #[state_cost]
    pub fn q(x: &State) -> f64 {
        x.x1 * x.x1 + x.x2 * x.x2
    }

    /// The monomials `x1^a x2^(d - a)` of degree `d = 2, 3, 4`, by degree, then by
    /// decreasing `a`.
    #[basis]
    pub fn monomials(x: &State) -> [f64; 12] {
        let (a, b) = (x.x1, x.x2);
        [
            a.powi(2),
            a * b,
            b.powi(2),
            a.powi(3),
            a.powi(2) * b,
            a * b.powi(2),
            b.powi(3),
            a.powi(4),
            a.powi(3) * b,
            a.powi(2) * b.powi(2),
            a * b.powi(3),
            b.powi(4),
        ]
    }
}
