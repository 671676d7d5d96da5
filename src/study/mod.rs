//! Studies over many runs: `mechlab sweep` (the product of swept values, in
//! parallel, optionally one shard of it), `mechlab merge` (shards into one) and
//! `mechlab report` (the paper's comparison table and Fig. 5/6).

pub mod merge;
pub mod plan;
pub mod plot;
pub mod report;
pub mod store;
pub mod sweep;
pub mod table;
