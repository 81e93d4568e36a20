//! The paper's studies over many clips and methods: `compare` (Tables 1-2),
//! the consistency of keys across gait cycles, gait detection, where keys
//! fall on the fastest stretch, and the Markdown tables they print.

pub mod compare;
pub mod consistency;
pub mod gait;
pub mod speed;
pub mod table;
