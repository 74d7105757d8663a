//! A free-flow hierarchy (Rosenblatt & Payton 1989, with Tyrrell's 1993
//! combination rule and temporal penalties): the action-selection level of
//! BISMARC (the paper's §3–§4, Fig. 3 and Fig. 7).
//!
//! The hierarchy is data: a directed graph of stimulus and action nodes,
//! built once with [`GraphBuilder`], drawn with [`to_dot`], and evaluated each
//! tick into preallocated buffers. Activation flows freely from motivations
//! and stimuli down to the action nodes; nothing is inhibited by a binary
//! switch, so conflicting behaviours combine (Fig. 3: a strong avoid-north and
//! a weak goal-west make the rover go west, not south). The selection then
//! takes the action node of highest activation and, for a multidirectional
//! action, its best compass bin.
//!
//! Both the rover (Find Cache, follow) and the lander (the mission strategy)
//! build their hierarchies on this crate, which depends on nothing of ours.

pub mod dot;
pub mod graph;
pub mod node;

pub use dot::to_dot;
pub use graph::{tyrrell, BuildError, Graph, GraphBuilder, Selection};
pub use node::{argmax, cosine_lobe, peak_heading, Direction, Edge, Node, NodeId, Rule, Width, BINS};

#[cfg(test)]
mod tests;
