#!/usr/bin/env bash
# A user's first build: a crate with one small model (the README's pendulum through
# #[costate::model]), a DDP solve and an MPC closed loop, built from nothing (a fresh target
# directory, so every dependency is compiled) against costate with
#   lean: default-features = false, features = ["std"] (the DSL, model, ddp, mpc; no faer, no rand)
#   full: the default features (everything)
# Reports the wall time and the CPU time (user + system) of `cargo build` (the dev profile, as a
# first `cargo run` pays; `--release` for the release profile). The crate's Cargo.lock is the
# workspace's, so the dependency versions are the tested ones.
#
#   bash scripts/lean_build_time.sh [lean|full] [--release] [RUNTIME_DIR]
#
# RUNTIME_DIR (default: this checkout's runtime/) lets the same crate time another checkout,
# e.g. `git archive HEAD~1 | tar -x -C /tmp/before` and then `... lean /tmp/before/runtime`.
set -euo pipefail
mode=${1:-lean}
profile=()
runtime=""
for arg in "${@:2}"; do
    case $arg in
        --release) profile=(--release) ;;
        *) runtime=$arg ;;
    esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
runtime=$(cd "${runtime:-$root/runtime}" && pwd)
case $mode in
    lean) dep="costate = { path = \"$runtime\", default-features = false, features = [\"std\"] }" ;;
    full) dep="costate = { path = \"$runtime\" }" ;;
    *) echo "usage: $0 [lean|full] [--release] [RUNTIME_DIR]" >&2; exit 2 ;;
esac
# inside the checkout, so that rust-toolchain.toml pins the compiler
dir=$root/target/lean-build-time/$mode-$(echo "$runtime" | md5sum | cut -c1-8)
rm -rf "$dir"
mkdir -p "$dir/src"
cp "$root/Cargo.lock" "$dir/Cargo.lock"
cat > "$dir/Cargo.toml" <<TOML
[package]
name = "lean-build-time"
version = "0.0.0"
edition = "2024"
publish = false

[dependencies]
$dep

[workspace]
TOML
cat > "$dir/src/main.rs" <<'RUST'
//! One small model, a DDP solve and an MPC closed loop: what a DSL + DDP + MPC user builds.
#![allow(missing_docs)]
use costate::ddp::{Method, Options, Problem, Solver, WarmStart};
use costate::model::Dynamics;
use costate::mpc::Mpc;
use costate::nalgebra::SVector;

#[costate::model]
pub mod pendulum {
    #[state]
    pub struct State {
        pub theta: f64,
        pub omega: f64,
    }

    #[control]
    pub struct Control {
        pub tau: f64,
    }

    #[params]
    pub struct Pendulum {
        #[default = 0.1]
        pub damping: f64,
    }

    #[dynamics(continuous, integrator = rk4, dt = 0.05)]
    pub fn f(x: &State, u: &Control, p: &Pendulum) -> State {
        State {
            theta: x.omega,
            omega: u.tau - p.damping * x.omega - 9.81 * x.theta.sin(),
        }
    }

    #[stage_cost]
    pub fn effort(_x: &State, u: &Control) -> f64 {
        0.01 * u.tau.powi(2)
    }

    #[terminal_cost]
    pub fn upright(x: &State) -> f64 {
        500.0 * (x.theta - 3.141592653589793).powi(2) + 50.0 * x.omega.powi(2)
    }
}

fn main() -> Result<(), costate::ddp::DdpError> {
    let model = pendulum::Pendulum::default();
    let problem = Problem::new(&model, &pendulum::Effort, &pendulum::Upright);
    let mut solver = Solver::<2, 1>::new(60);
    let zeros = vec![SVector::zeros(); 60];
    let x0 = SVector::from([0.0, 0.0]);
    let sol = solver.ddp(&problem, &x0, WarmStart::Controls(&zeros), &Options::default())?;
    let mut mpc = Mpc::<2, 1>::new(60, Method::Ddp, Options::default());
    let run = mpc.closed_loop(&problem, &x0, 20, |x, u, _| model.step(x, u))?;
    println!("DDP {:?} in {} iterations; MPC cost {}", sol.status, sol.iterations, run.cost);
    Ok(())
}
RUST
cd "$dir"
export CARGO_TARGET_DIR=$dir/target
# the sources are fetched first, so the time is the build's alone
cargo fetch --quiet
/usr/bin/time -f "%e %U %S" -o times cargo build "${profile[@]}" --quiet
read -r wall user sys < times
crates=$(cargo tree -e normal --prefix none | sort -u | wc -l)
# the program runs (a DDP solve and 20 MPC steps)
if [ ${#profile[@]} -gt 0 ]; then out=release; else out=debug; fi
"$CARGO_TARGET_DIR/$out/lean-build-time"
uses_faer=$(cargo tree -e normal -i faer > /dev/null 2>&1 && echo true || echo false)
uses_rand=$(cargo tree -e normal -i rand > /dev/null 2>&1 && echo true || echo false)
echo "RESULT {\"mode\": \"$mode\", \"profile\": \"${profile[*]:-dev}\", \"build_s\": $wall, \"cpu_s\": $(echo "$user + $sys" | bc), \"crates\": $crates, \"faer\": $uses_faer, \"rand\": $uses_rand}"
