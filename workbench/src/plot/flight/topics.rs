//! What a flight log offers the plots: columns of PX4 uORB topics by pyulog's flattened field
//! names (`q[0]`, `esc[0].esc_rpm`), in PX4's units (m NED, m/s, rad, rad/s, quaternion
//! w, x, y, z body→NED). The log adapters (ULog, tlog) implement [`Topics`]; nothing here
//! knows a file format.

/// One logged field: its samples and their times, seconds from the log's start.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Column {
    /// Sample times, s from the log's start, increasing.
    pub t_s: Vec<f64>,
    /// The field's values, one per time, in PX4's units.
    pub values: Vec<f64>,
}

/// A flight log read as uORB topics.
pub trait Topics {
    /// The column `field` of `topic` (instance 0), or None when the log has no such
    /// topic or field.
    fn column(&self, topic: &str, field: &str) -> Option<Column>;
}

/// Fields of one topic read together, on the topic's sample times: `N` value columns cut
/// to the shortest, or None when any field is missing.
pub(crate) fn fields<const N: usize>(
    src: &dyn Topics,
    topic: &str,
    names: [&str; N],
) -> Option<(Vec<f64>, [Vec<f64>; N])> {
    let mut columns = Vec::with_capacity(N);
    for name in names {
        columns.push(src.column(topic, name)?);
    }
    let len = columns
        .iter()
        .map(|c| c.t_s.len().min(c.values.len()))
        .min()?;
    let t_s = columns[0].t_s[..len].to_vec();
    let values = std::array::from_fn(|i| columns[i].values[..len].to_vec());
    Some((t_s, values))
}

/// The last finite value of `topic.field`, for quantities that are set once and kept (the
/// local frame's origin, home).
pub(crate) fn last_finite(src: &dyn Topics, topic: &str, field: &str) -> Option<f64> {
    src.column(topic, field)?
        .values
        .into_iter()
        .rev()
        .find(|v| v.is_finite())
}
