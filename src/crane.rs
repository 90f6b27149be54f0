//! Data of the HMF 2020K4 knuckle cylinder from the paper's Table 1, declared once and shared by
//! the controller's nominal model and the plant.

/// Piston diameter [m].
pub const D_PISTON: f64 = 0.15;
/// Rod diameter [m].
pub const D_ROD: f64 = 0.10;
/// Nominal valve flow at full command, 40 L/min [m3/s].
pub const Q_MAX: f64 = 40.0e-3 / 60.0;
