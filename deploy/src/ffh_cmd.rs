//! `bismarc ffh`: print one of the free-flow hierarchies the fleet runs, as
//! Graphviz (`--dot`) or as a plain node and edge list.

use std::fmt::Write;
use std::io::Write as _;
use std::process::ExitCode;

use ffh::{Graph, Rule, Width};

use crate::cli::{FfhArgs, FfhGraph};

pub fn run(args: &FfhArgs) -> ExitCode {
    let (title, graph) = match args.graph {
        FfhGraph::FindCache => ("Find Cache", rover::behaviors::FindCache::new(0).graph().clone()),
        FfhGraph::Follow => ("Follow", rover::behaviors::Follow::new().graph().clone()),
        FfhGraph::Strategy => ("Mission strategy", lander::strategy::Strategy::new().graph().clone()),
    };
    let text = if args.dot { ffh::to_dot(&graph, title) } else { listing(&graph, title) };
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`| head`) is not an error worth a message.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bismarc: cannot write to stdout: {e}");
            ExitCode::FAILURE
        }
    }
}

fn listing(graph: &Graph, title: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title}: {} nodes, {} edges", graph.nodes().len(), graph.edges().len());
    for node in graph.nodes() {
        let width = if node.width == Width::Directional { "8 dir" } else { "scalar" };
        let kind = if node.action { "action" } else { "" };
        let rule = match node.rule {
            Rule::Constant(v) => format!("const {v}"),
            Rule::Tyrrell { alpha, beta } => format!("Tyrrell α={alpha} β={beta}"),
            Rule::TemporalPenalty { base, recovery_per_s } => format!("penalty {base}^t, recovers {recovery_per_s}/s"),
            r => r.symbol().to_owned(),
        };
        let inputs: Vec<String> = graph
            .edges()
            .iter()
            .filter(|e| graph.node(e.to).name == node.name)
            .map(|e| format!("{}×{}", graph.node(e.from).name, e.weight))
            .collect();
        let watches = node.watches.map(|w| format!(" watches {}", graph.node(w).name)).unwrap_or_default();
        let _ = writeln!(s, "  {:<26} {:<7} {:<6} {rule}{watches}  <- {}", node.name, width, kind, inputs.join(", "));
    }
    s
}
