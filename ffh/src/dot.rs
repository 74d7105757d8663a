//! A graph as Graphviz `digraph` text, drawn in Tyrrell's notation as the
//! paper's Fig. 7 uses it: stimuli as ellipses, action nodes as bold
//! rectangles, temporal penalties as circles, the combination rule in the
//! label, directional nodes marked "8 dir". Negative links are red; the link
//! from a penalty to the action it watches is dotted (it carries time, not value).

use std::fmt::Write;

use crate::graph::Graph;
use crate::node::{Rule, Width};

/// The Graphviz text of `graph`, titled `title`.
pub fn to_dot(graph: &Graph, title: &str) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_dot(graph, title, &mut out);
    out
}

fn write_dot(graph: &Graph, title: &str, out: &mut String) -> std::fmt::Result {
    writeln!(out, "digraph \"{}\" {{", escape(title))?;
    writeln!(out, "  rankdir=TB;")?;
    writeln!(out, "  node [fontname=\"Helvetica\"];")?;
    for (i, node) in graph.nodes().iter().enumerate() {
        let dir = if node.width == Width::Directional { "\\n8 dir" } else { "" };
        let rule = match node.rule {
            Rule::Stimulus => String::new(),
            Rule::Constant(v) => format!("\\n= {v}"),
            Rule::Tyrrell { alpha, beta } => format!("\\nTyrrell α={alpha} β={beta}"),
            Rule::TemporalPenalty { base, recovery_per_s } => {
                format!("\\n{base}^t (recovers {recovery_per_s}/s)")
            }
            r => format!("\\n{}", r.symbol()),
        };
        let shape = match node.rule {
            Rule::Stimulus | Rule::Constant(_) => "shape=ellipse",
            Rule::TemporalPenalty { .. } => "shape=circle",
            _ if node.action => "shape=box, style=bold",
            _ => "shape=box",
        };
        writeln!(out, "  n{i} [label=\"{}{rule}{dir}\", {shape}];", escape(&node.name))?;
    }
    for e in graph.edges() {
        let colour = if e.weight < 0.0 { ", color=red, fontcolor=red" } else { "" };
        let spread = if e.spread == 0.0 { String::new() } else { format!(" ±{}", e.spread) };
        writeln!(out, "  n{} -> n{} [label=\"{}{spread}\"{colour}];", e.from.index(), e.to.index(), e.weight)?;
    }
    for (i, node) in graph.nodes().iter().enumerate() {
        if let Some(w) = node.watches {
            writeln!(out, "  n{} -> n{i} [style=dotted, arrowhead=none, label=\"stuck time\"];", w.index())?;
        }
    }
    writeln!(out, "}}")
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}
