//! Files in and out: clip formats (BVH and ASF/AMC, one folder each), the one
//! reader every command reads through, the one writer every output goes
//! through, and escaping names for where they are shown.

pub mod asfamc;
pub mod bvh;
pub mod escape;
pub mod input;
pub mod output;
