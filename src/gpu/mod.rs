//! What the host and the kernels share, each written once: the `Gpu*` Pod
//! mirrors of the WGSL structs ([`layout`]), the constants and tags both
//! sides use ([`constants`]), and the table of bindings from which the WGSL
//! declarations, bind group layouts and bind groups are made ([`bindings`]).

pub mod bindings;
pub mod constants;
pub mod layout;
pub mod split;

pub use bindings::Kernel;
pub use layout::*;
