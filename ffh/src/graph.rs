//! Building a free-flow hierarchy once, then evaluating it every tick.
//!
//! The builder checks the graph (names, widths, inputs, no cycles) and lays
//! it out for evaluation: nodes in topological order, incoming edges grouped
//! per node, one value buffer per node. After `build`, evaluation, selection
//! and the temporal-penalty clock touch only those buffers: nothing is
//! allocated per tick.

use thiserror::Error;

use crate::node::{argmax, peak_heading, Direction, Edge, Node, NodeId, Rule, Width, BINS};

/// Why a graph could not be built (a programming error in the graph's one
/// construction site, reported instead of panicking).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum BuildError {
    #[error("node `{0}` is declared twice")]
    DuplicateName(String),
    #[error("edge into `{0}`: stimulus, constant and temporal-penalty nodes take no inputs")]
    InputToLeaf(String),
    #[error("node `{0}` combines its inputs but has none")]
    NoInputs(String),
    #[error("edge `{from}` → `{to}`: a directional node cannot feed a scalar one")]
    WidthMismatch { from: String, to: String },
    #[error("temporal penalty `{penalty}` watches `{watched}`, which is not an action node")]
    WatchesNonAction { penalty: String, watched: String },
    #[error("the graph has a cycle through `{0}`")]
    Cycle(String),
    #[error("the graph has no action node")]
    NoAction,
    #[error("a graph holds at most {} nodes", u16::MAX)]
    TooManyNodes,
}

/// Declares nodes and edges; `build` checks and lays them out.
#[derive(Debug, Default)]
pub struct GraphBuilder {
    nodes: Vec<Node>,
    edges: Vec<Edge>,
    persistence: f32,
    error: Option<BuildError>,
}

impl GraphBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    fn add(&mut self, name: &str, rule: Rule, width: Width, action: bool, watches: Option<NodeId>) -> NodeId {
        if self.error.is_none() {
            if self.nodes.iter().any(|n| n.name == name) {
                self.error = Some(BuildError::DuplicateName(name.to_owned()));
            } else if self.nodes.len() >= u16::MAX as usize {
                self.error = Some(BuildError::TooManyNodes);
            }
        }
        let id = NodeId(self.nodes.len().min(u16::MAX as usize - 1) as u16);
        self.nodes.push(Node { name: name.to_owned(), rule, width, action, watches });
        id
    }

    /// A node whose value the caller sets before each evaluation.
    pub fn stimulus(&mut self, name: &str, width: Width) -> NodeId {
        self.add(name, Rule::Stimulus, width, false, None)
    }

    /// A scalar node of fixed value (a motivation).
    pub fn constant(&mut self, name: &str, value: f32) -> NodeId {
        self.add(name, Rule::Constant(value), Width::Scalar, false, None)
    }

    /// An internal node combining its inputs by `rule`.
    pub fn node(&mut self, name: &str, rule: Rule, width: Width) -> NodeId {
        self.add(name, rule, width, false, None)
    }

    /// An action node: it combines its inputs by `rule` and takes part in the selection.
    pub fn action(&mut self, name: &str, rule: Rule, width: Width) -> NodeId {
        self.add(name, rule, width, true, None)
    }

    /// A scalar temporal penalty `base^elapsed` on how long `watches` has been
    /// the winner without progress; `recovery_per_s` elapsed seconds are
    /// forgiven per second while `watches` is not the winner.
    pub fn temporal_penalty(&mut self, name: &str, base: f32, recovery_per_s: f32, watches: NodeId) -> NodeId {
        self.add(name, Rule::TemporalPenalty { base, recovery_per_s }, Width::Scalar, false, Some(watches))
    }

    /// A preference link `from` → `to` of the given weight.
    pub fn edge(&mut self, from: NodeId, to: NodeId, weight: f32) -> &mut Self {
        self.edge_spread(from, to, weight, 0.0)
    }

    /// A preference link whose directional source also lends `spread` of each
    /// neighbouring bin's value to a bin.
    pub fn edge_spread(&mut self, from: NodeId, to: NodeId, weight: f32, spread: f32) -> &mut Self {
        self.edges.push(Edge { from, to, weight, spread });
        self
    }

    /// Hysteresis of the selection: a challenger replaces the last winner only
    /// when its activation exceeds the winner's by `margin · |winner|`. Without
    /// it two nearly equal actions dither tick by tick.
    pub fn persistence(&mut self, margin: f32) -> &mut Self {
        self.persistence = margin.max(0.0);
        self
    }

    pub fn build(self) -> Result<Graph, BuildError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let GraphBuilder { nodes, mut edges, persistence, .. } = self;
        let n = nodes.len();
        let name = |id: NodeId| nodes[id.index()].name.clone();
        for e in &edges {
            let to = &nodes[e.to.index()];
            if !to.rule.combines() {
                return Err(BuildError::InputToLeaf(to.name.clone()));
            }
            if to.width == Width::Scalar && nodes[e.from.index()].width == Width::Directional {
                return Err(BuildError::WidthMismatch { from: name(e.from), to: name(e.to) });
            }
        }
        for (i, node) in nodes.iter().enumerate() {
            if node.rule.combines() && !edges.iter().any(|e| e.to.index() == i) {
                return Err(BuildError::NoInputs(node.name.clone()));
            }
            if let Some(w) = node.watches {
                if !nodes[w.index()].action {
                    return Err(BuildError::WatchesNonAction { penalty: node.name.clone(), watched: name(w) });
                }
            }
        }
        let actions: Vec<NodeId> = (0..n).filter(|&i| nodes[i].action).map(|i| NodeId(i as u16)).collect();
        if actions.is_empty() {
            return Err(BuildError::NoAction);
        }
        edges.sort_by_key(|e| e.to);
        let mut in_start = vec![0u32; n + 1];
        for e in &edges {
            in_start[e.to.index() + 1] += 1;
        }
        for i in 0..n {
            in_start[i + 1] += in_start[i];
        }
        let order = topological_order(n, &edges).map_err(|i| BuildError::Cycle(nodes[i].name.clone()))?;
        let mut values = vec![[0.0; BINS]; n];
        for (v, node) in values.iter_mut().zip(&nodes) {
            if let Rule::Constant(c) = node.rule {
                *v = [c; BINS];
            }
        }
        Ok(Graph { elapsed: vec![0.0; n], nodes, edges, in_start, order, values, actions, persistence, winner: None })
    }
}

/// Kahn's algorithm in declaration order (so the layout is deterministic);
/// on a cycle, the index of a node on it.
fn topological_order(n: usize, edges: &[Edge]) -> Result<Vec<u16>, usize> {
    let mut indegree = vec![0usize; n];
    for e in edges {
        indegree[e.to.index()] += 1;
    }
    let mut order: Vec<u16> = (0..n).filter(|&i| indegree[i] == 0).map(|i| i as u16).collect();
    let mut head = 0;
    while head < order.len() {
        let i = order[head] as usize;
        head += 1;
        for e in edges.iter().filter(|e| e.from.index() == i) {
            let t = e.to.index();
            indegree[t] -= 1;
            if indegree[t] == 0 {
                order.push(t as u16);
            }
        }
    }
    match (0..n).find(|&i| indegree[i] > 0) {
        Some(i) => Err(i),
        None => Ok(order),
    }
}

/// What the selection chose this evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    pub action: NodeId,
    /// The action's activation (a directional action: its best bin).
    pub activation: f32,
    /// For a directional action: the best bin.
    pub direction: Option<Direction>,
    /// For a directional action: the peak heading refined between bins.
    pub heading_rad: Option<f32>,
}

/// A built free-flow hierarchy with its value buffers.
#[derive(Debug, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    /// Sorted by target; `in_start[j]..in_start[j+1]` are node j's inputs.
    edges: Vec<Edge>,
    in_start: Vec<u32>,
    order: Vec<u16>,
    values: Vec<[f32; BINS]>,
    /// Per temporal-penalty node: stuck seconds of the action it watches.
    elapsed: Vec<f32>,
    actions: Vec<NodeId>,
    persistence: f32,
    winner: Option<NodeId>,
}

impl Graph {
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.index()]
    }

    /// The node of that name.
    pub fn find(&self, name: &str) -> Option<NodeId> {
        self.nodes.iter().position(|n| n.name == name).map(|i| NodeId(i as u16))
    }

    /// Action nodes in declaration order.
    pub fn actions(&self) -> &[NodeId] {
        &self.actions
    }

    /// Set a scalar stimulus (values set on other nodes are overwritten by evaluation).
    pub fn set(&mut self, id: NodeId, value: f32) {
        debug_assert_eq!(self.nodes[id.index()].rule, Rule::Stimulus, "set on a non-stimulus node");
        self.values[id.index()] = [value; BINS];
    }

    /// Set a directional stimulus, bins clockwise from north.
    pub fn set_bins(&mut self, id: NodeId, bins: [f32; BINS]) {
        debug_assert_eq!(self.nodes[id.index()].rule, Rule::Stimulus, "set on a non-stimulus node");
        self.values[id.index()] = bins;
    }

    /// A node's bins (a scalar node holds its value in all eight).
    pub fn bins(&self, id: NodeId) -> &[f32; BINS] {
        &self.values[id.index()]
    }

    /// A node's activation: its value, or its best bin if directional.
    pub fn activation(&self, id: NodeId) -> f32 {
        let v = &self.values[id.index()];
        match self.nodes[id.index()].width {
            Width::Scalar => v[0],
            Width::Directional => v[argmax(v)],
        }
    }

    /// The last selection's winner.
    pub fn winner(&self) -> Option<NodeId> {
        self.winner
    }

    /// Stuck seconds a temporal-penalty node currently counts.
    pub fn elapsed_s(&self, penalty: NodeId) -> f32 {
        self.elapsed[penalty.index()]
    }

    /// Forget the stuck time of every penalty watching `action` (e.g. it has a new goal).
    pub fn reset_penalties(&mut self, action: NodeId) {
        for (node, e) in self.nodes.iter().zip(self.elapsed.iter_mut()) {
            if node.watches == Some(action) {
                *e = 0.0;
            }
        }
    }

    /// Evaluate every node in topological order, then select the action.
    pub fn evaluate(&mut self) -> Selection {
        for k in 0..self.order.len() {
            let j = self.order[k] as usize;
            self.evaluate_node(j);
        }
        self.select()
    }

    fn evaluate_node(&mut self, j: usize) {
        let node = &self.nodes[j];
        let rule = node.rule;
        let bins = if node.width == Width::Scalar { 1 } else { BINS };
        match rule {
            Rule::Stimulus | Rule::Constant(_) => return,
            Rule::TemporalPenalty { base, .. } => {
                self.values[j] = [base.powf(self.elapsed[j]); BINS];
                return;
            }
            Rule::Additive | Rule::Multiplicative | Rule::Tyrrell { .. } => {}
        }
        let inputs = &self.edges[self.in_start[j] as usize..self.in_start[j + 1] as usize];
        let mut out = [0.0; BINS];
        for (k, o) in out.iter_mut().enumerate().take(bins) {
            let prefs = inputs.iter().map(|e| self.preference(e, k));
            *o = match rule {
                Rule::Additive => prefs.sum(),
                Rule::Multiplicative => prefs.product(),
                Rule::Tyrrell { alpha, beta } => tyrrell(prefs, alpha, beta),
                _ => 0.0,
            };
        }
        if bins == 1 {
            out = [out[0]; BINS];
        }
        self.values[j] = out;
    }

    /// P_ij for bin `k`.
    fn preference(&self, e: &Edge, k: usize) -> f32 {
        let src = &self.values[e.from.index()];
        let v = if e.spread != 0.0 && self.nodes[e.from.index()].width == Width::Directional {
            src[k] + e.spread * (src[(k + BINS - 1) % BINS] + src[(k + 1) % BINS])
        } else {
            src[k]
        };
        e.weight * v
    }

    fn select(&mut self) -> Selection {
        let mut best = self.actions[0];
        let mut best_a = self.activation(best);
        for &a in &self.actions[1..] {
            let v = self.activation(a);
            if v > best_a {
                best = a;
                best_a = v;
            }
        }
        if let Some(w) = self.winner {
            let w_a = self.activation(w);
            if best != w && best_a <= w_a + self.persistence * w_a.abs() {
                best = w;
                best_a = w_a;
            }
        }
        self.winner = Some(best);
        let (direction, heading_rad) = match self.nodes[best.index()].width {
            Width::Scalar => (None, None),
            Width::Directional => {
                let v = &self.values[best.index()];
                (Some(Direction::from_bin(argmax(v))), Some(peak_heading(v)))
            }
        };
        Selection { action: best, activation: best_a, direction, heading_rad }
    }

    /// Advance the temporal-penalty clocks by `dt_s` after a selection.
    ///
    /// For each penalty node watching action a:
    /// - a is the current winner and `progress` is false → elapsed += dt_s;
    /// - a is the current winner and `progress` is true → elapsed = 0;
    /// - a is not the winner → elapsed −= recovery_per_s · dt_s (not below 0).
    ///
    /// The penalty's value at the next evaluation is base^elapsed.
    pub fn advance(&mut self, dt_s: f32, progress: bool) {
        let dt = dt_s.max(0.0);
        for (node, e) in self.nodes.iter().zip(self.elapsed.iter_mut()) {
            let (Rule::TemporalPenalty { recovery_per_s, .. }, Some(watched)) = (node.rule, node.watches) else {
                continue;
            };
            if self.winner == Some(watched) {
                *e = if progress { 0.0 } else { *e + dt };
            } else {
                *e = (*e - recovery_per_s * dt).max(0.0);
            }
        }
    }

    /// Capacities of every buffer, to check evaluation never grows them.
    pub fn buffer_capacities(&self) -> [usize; 6] {
        [
            self.nodes.capacity(),
            self.edges.capacity(),
            self.order.capacity(),
            self.values.capacity(),
            self.elapsed.capacity(),
            self.actions.capacity(),
        ]
    }
}

/// Tyrrell's rule over one bin's preferences; a zero preference is neither
/// positive nor negative, and a missing side contributes 0.
pub fn tyrrell(prefs: impl Iterator<Item = f32>, alpha: f32, beta: f32) -> f32 {
    let (mut max_p, mut sum_p, mut any_p) = (f32::MIN, 0.0, false);
    let (mut min_n, mut sum_n, mut any_n) = (f32::MAX, 0.0, false);
    for p in prefs {
        if p > 0.0 {
            max_p = max_p.max(p);
            sum_p += p;
            any_p = true;
        } else if p < 0.0 {
            min_n = min_n.min(p);
            sum_n += p;
            any_n = true;
        }
    }
    let pos = if any_p { (max_p + alpha * sum_p) / (1.0 + alpha) } else { 0.0 };
    let neg = if any_n { (min_n + beta * sum_n) / (1.0 + beta) } else { 0.0 };
    pos + neg
}
