#[costate::model]
struct NotAModule {
    a: f64,
}

fn main() {}
