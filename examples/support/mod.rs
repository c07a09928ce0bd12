//! Support code shared by the examples: figures (plotters, PNG), CSV files and
//! the command line (`--out DIR`, `--quick`, `--help`).
//!
//! Each example includes it with `mod support;` and compiles its own copy, so
//! functions one example does not use are expected: dead code is allowed here.
//!
//! ```ignore
//! mod support;
//! use support::{Cli, Figure, Panel, Series};
//!
//! fn run() -> support::Result<()> {
//!     let Some(cli) = Cli::from_env("fig99", "what the example draws")? else {
//!         return Ok(()); // --help was printed
//!     };
//!     let pts: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, (i as f64).sqrt())).collect();
//!     let fig = Figure::new(1, 1).panel(
//!         Panel::new("(a) square root")
//!             .x_label("x")
//!             .y_label("√x")
//!             .series(Series::line(pts.clone()).label("√x")),
//!     );
//!     cli.save_figure(&fig, "fig99.png")?;
//!     let rows: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
//!     cli.save_csv("fig99.csv", &["x", "sqrt_x"], &rows)?;
//!     Ok(())
//! }
//!
//! fn main() {
//!     support::exit_on_error(run());
//! }
//! ```

// Re-exports and helpers unused by one example are used by another.
#![allow(dead_code, unused_imports)]

pub mod cli;
pub mod csv;
pub mod disk;
pub mod duffing;
pub mod fig02;
pub mod hb_march;
pub mod mistuning;
pub mod modal_figs;
pub mod model_forms;
pub mod oscillators;
pub mod plot;
pub mod set_valued_forced;
pub mod sweep_disk;

pub use cli::Cli;
pub use csv::write_csv;
pub use plot::{color, Figure, Legend, Panel, Series, PALETTE};
pub use plotters::style::RGBColor;

/// The error type of the examples: anything that can be displayed.
pub type BoxError = Box<dyn std::error::Error>;

/// `Result` of the examples.
pub type Result<T, E = BoxError> = std::result::Result<T, E>;

/// Turns any displayable error (plotters' errors, font errors, …) into a
/// [`BoxError`] with some context.
pub fn err<E: std::fmt::Display>(context: &str) -> impl FnOnce(E) -> BoxError + '_ {
    move |e| format!("{context}: {e}").into()
}

/// The thin `main` of every example: on error print it and exit with status 1.
pub fn exit_on_error(result: Result<()>) {
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// The examples' sweep executor: batches of `self.0` tasks per thread on
/// rayon's pool (rayon is a dev-dependency, so the examples run in parallel
/// without the feature `parallel`).
pub struct Rayon(pub usize);

impl stickslip::sweep::Executor for Rayon {
    fn batch(&self) -> usize {
        self.0.max(1) * rayon::current_num_threads().max(1)
    }
    fn map<R: Send, F: Fn(usize) -> R + Sync>(&self, ids: &[usize], f: F) -> Vec<R> {
        use rayon::prelude::*;
        ids.par_iter().map(|&i| f(i)).collect()
    }
}

/// `n ≥ 2` equally spaced values from `a` to `b`, both included (`[a]` for `n < 2`).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![a];
    }
    let h = (b - a) / (n - 1) as f64;
    (0..n)
        .map(|i| if i + 1 == n { b } else { a + h * i as f64 })
        .collect()
}

/// A bracket `(lo, hi)` located by bisection, for printing: `[lo, hi]`, or
/// `not found` where the sweep found none.
pub fn bracket(b: Option<(f64, f64)>) -> String {
    match b {
        Some((lo, hi)) => format!("[{lo:.5}, {hi:.5}]"),
        None => "not found".into(),
    }
}

/// A table cell of width `width` with `decimals` decimals, `—` for a value
/// the source does not give (NaN).
pub fn cell(x: f64, width: usize, decimals: usize) -> String {
    if x.is_nan() {
        format!("{:>width$}", "—")
    } else {
        format!("{x:>width$.decimals$}")
    }
}

#[cfg(test)]
mod format_tests {
    use super::*;

    #[test]
    fn brackets_and_missing_cells_print_plainly() {
        assert_eq!(bracket(Some((0.40625, 0.4125))), "[0.40625, 0.41250]");
        assert_eq!(bracket(None), "not found");
        assert_eq!(cell(f64::NAN, 7, 2), "      —");
        assert_eq!(cell(43.0, 7, 2), "  43.00");
    }
}
