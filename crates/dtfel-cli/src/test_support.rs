//! Internal items that the unit tests in `tests/all/internals` check directly,
//! one submodule per source file, naming the items its tests use. Not part of
//! any API.

/// `exit`.
pub mod exit {
    pub use crate::exit::{UsageError, one_line, usage};
}

/// `figures`.
pub mod figures {
    pub use crate::figures::{
        DEFAULT_SIZE, LineStyle, Marker, Panel, RegionFigure, RegionLayer, Rgb, Series,
        TimeSeriesFigure, YAxis, YScale, axis_title, cell_edges, decimate, display_axis, fmt_tick,
        fwd, nice_ticks, pixel_segments, region_figure, region_figure_sized, time_series_figure,
        with_suffix,
    };
}

/// `limits`.
pub mod limits {
    pub use crate::limits::{MAX_GRID_POINTS, TABLE, cores, grid_points, threads};
}

/// `output`.
pub mod output {
    pub use crate::output::{
        OutputDir, OutputError, STAGING, bytes, create_fresh_out_dir, free_space, fresh_out_dir,
        fresh_out_dir_in, is_output_error, prepare_out_dir, remove_stale_staging, staging_owner,
        write_atomic, write_atomic_with, write_csv, write_json,
    };
}

/// `parse`.
pub mod parse {
    pub use crate::parse::{MAX_LIST, number_list};
}

/// `cmd::reproduce::robust`.
pub mod robust {
    pub use crate::cmd::reproduce::robust::{CASES, ThetaSink, short};
}

/// `cmd::simulate`.
pub mod simulate {
    pub use crate::cmd::simulate::PlotData;
}

/// `scenario_file`.
pub mod scenario_file {
    pub use crate::scenario_file::parse_spec;
}
