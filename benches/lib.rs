//! Shared helpers of the criterion benches in `benches/benches/`: each bench file measures one hot path of parse3d.
