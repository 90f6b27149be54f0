//! Adaptive feedforward controller (paper Eqs. 7-12, 20-28) and reference generator.
