//! GPU plumbing that knows nothing of physics: shader sources and owned RenderingDevice
//! resources.

pub mod device;
pub mod source;
pub mod timestamps;
