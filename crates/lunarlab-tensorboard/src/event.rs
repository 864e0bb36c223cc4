//! The three messages of `tensorflow/core/util/event.proto` and
//! `summary.proto` that scalars need, with their field numbers; the
//! fields left out (graphs, images, histograms, tensors, plugin data) are
//! skipped by readers that do not know them, and by this crate.

/// `tensorflow.Event`: a wall time, a step, and either the file version
/// (the first event of a file) or a summary.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Event {
    /// Seconds since the Unix epoch.
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    /// The step the values belong to (env steps, in lunarlab).
    #[prost(int64, tag = "2")]
    pub step: i64,
    /// `brain.Event:2` in a file's first event.
    #[prost(string, optional, tag = "3")]
    pub file_version: Option<String>,
    /// The values at this step.
    #[prost(message, optional, tag = "5")]
    pub summary: Option<Summary>,
}

/// `tensorflow.Summary`: the values of one event.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Summary {
    /// The values.
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<Value>,
}

/// `tensorflow.Summary.Value`: one scalar.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Value {
    /// The scalar's name, e.g. `episode/return`.
    #[prost(string, tag = "1")]
    pub tag: String,
    /// The scalar, as a 32-bit float.
    #[prost(float, optional, tag = "2")]
    pub simple_value: Option<f32>,
}
