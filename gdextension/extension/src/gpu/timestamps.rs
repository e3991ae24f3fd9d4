//! GPU timestamps: the ones Godot captured for the frame it last finished, and the time each
//! profiled pass took.

use godot::classes::RenderingDevice;
use godot::prelude::*;

/// The timestamps of the frame Godot last finished whose names start with `prefix`: each name
/// without the prefix, and its GPU time (ns), in the order they were captured.
pub fn captured(rd: &Gd<RenderingDevice>, prefix: &str) -> Vec<(String, u64)> {
    (0..rd.get_captured_timestamps_count())
        .filter_map(|i| {
            let name = rd.get_captured_timestamp_name(i).to_string();
            let what = name.strip_prefix(prefix)?.to_owned();
            Some((what, rd.get_captured_timestamp_gpu_time(i)))
        })
        .collect()
}

/// The milliseconds of each `pass NAME` timestamp of `stamps` since the one before it, by NAME.
pub fn pass_times(stamps: &[(String, u64)]) -> Vec<(String, f64)> {
    stamps
        .windows(2)
        .filter_map(|w| {
            let pass = w[1].0.strip_prefix("pass ")?;
            Some((pass.to_owned(), ms(w[1].1.saturating_sub(w[0].1))))
        })
        .collect()
}

/// Milliseconds of a span of GPU time (Godot reports timestamps in nanoseconds).
pub fn ms(nanoseconds: u64) -> f64 {
    nanoseconds as f64 / 1.0e6
}
