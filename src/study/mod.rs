//! Studies over many runs: `mechlab sweep` (the product of swept values, in
//! parallel, optionally one shard of it), `mechlab generate` (a benchmark of
//! random mechanisms), `mechlab suite` (many scenes in parallel, summarised per
//! class), `mechlab merge` (shards into one), `mechlab report` (tables and
//! figures of any sweep or suite, the paper's comparison for the paper's study)
//! and `mechlab compare` (two studies of the same scenes, pair by pair).

pub mod claims;
pub mod compare;
pub mod failures;
pub mod furniture;
pub mod generate;
pub mod merge;
pub mod paired;
pub mod pipeline;
pub mod plan;
pub mod plot;
pub mod report;
pub mod series;
pub mod stats;
pub mod store;
pub mod suite;
pub mod sweep;
pub mod table;
