//! Agent colours.

use foxglove::messages::Color;

/// Tableau-10 palette, RGB in 0..1.
const PALETTE: [[f64; 3]; 10] = [
    [0.122, 0.467, 0.706],
    [1.000, 0.498, 0.055],
    [0.173, 0.627, 0.173],
    [0.839, 0.153, 0.157],
    [0.580, 0.404, 0.741],
    [0.549, 0.337, 0.294],
    [0.890, 0.467, 0.761],
    [0.498, 0.498, 0.498],
    [0.737, 0.741, 0.133],
    [0.090, 0.745, 0.812],
];

/// Agent `i`'s colour with opacity `alpha` (0..1).
pub(crate) fn agent(i: usize, alpha: f64) -> Color {
    let [r, g, b] = PALETTE[i % PALETTE.len()];
    Color { r, g, b, a: alpha }
}

/// The hazard yellow of uncontrolled bodies (no agent has it), opacity `alpha`.
pub(crate) fn uncontrolled(alpha: f64) -> Color {
    Color { r: 1.0, g: 0.84, b: 0.0, a: alpha }
}

/// A neutral grey with opacity `alpha`.
pub(crate) fn grey(level: f64, alpha: f64) -> Color {
    Color { r: level, g: level, b: level, a: alpha }
}
