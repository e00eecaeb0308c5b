//! Output files: atomic writes, CSV and JSON.
