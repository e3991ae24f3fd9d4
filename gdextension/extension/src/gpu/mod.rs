//! GPU plumbing that knows nothing of physics: shader sources, shared layouts, owned
//! RenderingDevice resources.

pub mod device;
pub mod layout;
pub mod source;
