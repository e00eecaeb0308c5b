//! Figures (plotters, embedded font): SVG and PNG.
