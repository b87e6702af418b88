//! Work done once: the parts of a group of functions that do not change between the
//! calls that share them are hoisted into *stages*, computed once and read by name.
//!
//! - A family's **prelude** holds what its members' functions compute that does not
//!   depend on the member (the yoke angle's trigonometry, the accumulators'
//!   pressures): the runtime computes it once per instant for each group of
//!   functions it calls together (the rates, the Jacobian, the reaction solve, the
//!   generalized forces, the frame) and passes it to every member, each group's in its own
//!   struct (`RatesPrelude`, `ReactionsPrelude`, …; a field per family).
//! - The rates' prelude reads no state, so that it is computed once per instant for
//!   every iterate of the integrator; what the members share that reads the global
//!   states (the accumulators' pressures) is the rates' **states tier**
//!   (`RatesStates`, read through `v.rates_states`), computed at every call.
//! - A family's **member stage** holds what a member's reaction blocks, sums and
//!   friction share that does not depend on the reactions solved so far (the
//!   member's kinematics, its sliding speeds): the runtime computes it once per
//!   member and instant, with the table's `member_stage`, and every solve at that
//!   instant (each friction iterate, each source's share) passes it to every block
//!   through `v.reactions_member`; the rates and the generalized forces have member
//!   stages of their own.
//! - The reaction solve's member stage is two: its **motion** (`v.reactions_motion`,
//!   the table's `member_motion`) holds what reads no acceleration either (the
//!   member's positions and velocities, its sliding speeds), and the member stage
//!   the rest (the accelerations' terms). The free coordinates' accelerations are
//!   iterated at fixed positions and velocities, each iterate with a reaction
//!   solve: the motion is computed once for all of them.
//! - A member's motion and stages (their signature, [`Signature::Member`]) read the
//!   positions and velocities, the global states and runtime values, the prelude
//!   and the member's own variables, never another member's or the sums: the
//!   runtime's Jacobian relies on it, taking every other member's motion and
//!   stage from the base evaluation where a difference moves one member's states
//!   (`physics::dynamics::Reuse` in the runtime).
//! - The generalized forces' member stage reads that motion too (`v.reactions_motion`):
//!   both are evaluated at the same positions and velocities, so the member's
//!   kinematics are computed once for the reaction solve and the equations of motion.
//! - The **global stage** does the same for the global reaction blocks and
//!   friction, through `v.stage`; it is two as well: its motion
//!   (`v.global_motion`, what reads no acceleration, levels 0) computed once per
//!   positions and velocities and read by the global generalized forces too, and
//!   the stage (level 2) at each solve's accelerations.
//! - A field of the reaction solve's member stage or global stage that is affine
//!   in the accelerations (the bodies' inertial terms are) is computed as its part
//!   at rest plus each acceleration times its coefficient
//!   ([`crate::sym::Graph::affine_in`], [`affine_forms`]): the part at rest and the
//!   coefficients read no acceleration, so the motion (the global motion) holds
//!   what they are made of, and each iterate of the free coordinates'
//!   accelerations computes the form alone (the canonical form spreads the part at
//!   rest into its terms and a coefficient into its factors, each a field or a
//!   parameter), where it computed the whole stage again. The fields keep their
//!   names and readers; their values move in the last bits. In the reaction
//!   solve's group what reads an acceleration is at level 2 even where the members
//!   share it, so that its prelude reads none and is computed once per positions
//!   and velocities (the runtime reads `prelude_reads_accelerations`).
//! - The **frame** (a member's bodies' motions, joints' geometry and loads, which a
//!   sample's checks compute all together) has a prelude and a member stage too
//!   (`FramePrelude`, `FrameMember`) of what reads the positions, velocities and
//!   accelerations alone, but its member stage holds only what two or more of the
//!   member's entities share: what one entity alone computes stays in its own
//!   function, so that an edit of the entity changes its function and not the
//!   stage.
//!
//! Each node of a group's functions gets a level: 0 (the prelude) if it reads only
//! parameters, coordinates and global states and runtime values; 2 (the member
//! stage) if it also reads the member (its index, parameters, states, runtime
//! values), 1 (the motion) for such a node of the reaction solve that reads no
//! acceleration, and for a node of the generalized forces that the motion holds; 3 if it reads reactions, friction or source weights, which change
//! between the calls. In the frame, 3 is also what reads the hydraulics (a load's
//! pressures) and what one entity alone computes. A node's level is at least its
//! operands'. A function computes its nodes at or above its level and reads the
//! largest ones below it from the stages. Hoisting changes where an expression is
//! computed, never the expression; a sum some of whose terms a stage holds may be
//! added in another order, which can move its value in the last bits (the frame moved
//! the bodies' motions so).

use crate::dynamics::Dynamics;
use crate::lower::Lowerer;
use crate::naming::{Namer, heights, model_names};
use crate::plan::{Function, Kind, Plan, Ret, Signature};
use crate::reactions::Reactions;
use crate::sym::{Graph, Node, NodeId, Sym};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// One stage: the struct it fills and the nodes it holds, in evaluation order
/// (by height, then canonical order).
#[derive(Clone, Debug)]
pub struct Stage {
    /// The generated function that computes it.
    pub function: String,
    /// The generated struct that holds it.
    pub type_name: String,
    /// The generated struct the runtime keeps it in between calls.
    pub holder: Holder,
    /// Its field in that struct.
    pub field: String,
    /// The family whose members share it, `None` for the global stage.
    pub family: Option<usize>,
    /// The node each field holds.
    pub fields: Vec<NodeId>,
    /// Each field's name, for what it computes.
    pub names: Vec<String>,
}

/// A group of functions the runtime calls together at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// The hydraulic rates, at every iterate of the integrator.
    Rates,
    /// The rates' Jacobian.
    Jacobian,
    /// The reaction blocks, sums and friction, at every solve.
    Reactions,
    /// The free coordinates' generalized forces and inertia, at every iterate of
    /// the accelerations.
    Dynamics,
    /// The bodies' motions, the joints' geometry and the loads, each member's all
    /// together (a sample's checks, the kinematics' record).
    Frame,
}

impl Group {
    /// The group's name, in the stages' functions, structs and fields.
    pub fn name(self) -> &'static str {
        match self {
            Group::Rates => "rates",
            Group::Jacobian => "jacobian",
            Group::Reactions => "reactions",
            Group::Dynamics => "dynamics",
            Group::Frame => "frame",
        }
    }
}

/// Where the runtime keeps a stage between the calls that read it: the generated
/// struct, and the field of `Vars` that a call reads it through. Each group's stages
/// have their own struct, so that a caller keeps what its calls read and no more.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Holder {
    /// `RatesPrelude` and the like, read through `v.rates_prelude`: one per group
    /// and instant, for every member, with a field per family.
    Prelude(Group),
    /// `ReactionsMember` and the like, read through `v.reactions_member`: one per
    /// group, member and instant.
    Member(Group),
    /// `ReactionsMotion`, read through `v.reactions_motion`: one per member and
    /// positions and velocities.
    Motion(Group),
    /// `RatesStates`, read through `v.rates_states`: what a group's members share
    /// that reads the global states, one per call, beside the prelude computed
    /// once per instant.
    States(Group),
    /// `GlobalStage`, read through `v.stage`: one per instant.
    Global,
    /// `GlobalMotion`, read through `v.global_motion`: what the global stage holds
    /// that reads no acceleration, one per positions and velocities.
    GlobalMotion,
}

impl Holder {
    /// Every holder the tables emit, each group's even where no stage fills it, so
    /// that the runtime can name it: the Jacobian's members share no stage.
    pub const ALL: [Holder; 13] = [
        Holder::Prelude(Group::Rates),
        Holder::States(Group::Rates),
        Holder::Prelude(Group::Jacobian),
        Holder::Prelude(Group::Reactions),
        Holder::Prelude(Group::Dynamics),
        Holder::Prelude(Group::Frame),
        Holder::Member(Group::Rates),
        Holder::Motion(Group::Reactions),
        Holder::Member(Group::Reactions),
        Holder::Member(Group::Dynamics),
        Holder::Member(Group::Frame),
        Holder::GlobalMotion,
        Holder::Global,
    ];

    /// The generated struct.
    pub fn type_name(self) -> String {
        match self {
            Holder::Prelude(g) => format!("{}Prelude", camel(g.name())),
            Holder::Member(g) => format!("{}Member", camel(g.name())),
            Holder::Motion(g) => format!("{}Motion", camel(g.name())),
            Holder::States(g) => format!("{}States", camel(g.name())),
            Holder::Global => "GlobalStage".into(),
            Holder::GlobalMotion => "GlobalMotion".into(),
        }
    }

    /// The field of `Vars` that holds it.
    pub fn var(self) -> String {
        match self {
            Holder::Prelude(g) => format!("{}_prelude", g.name()),
            Holder::Member(g) => format!("{}_member", g.name()),
            Holder::Motion(g) => format!("{}_motion", g.name()),
            Holder::States(g) => format!("{}_states", g.name()),
            Holder::Global => "stage".into(),
            Holder::GlobalMotion => "global_motion".into(),
        }
    }
}

/// How a function reads a stage: through an argument named `binding`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageRead {
    /// The stage read, an index into [`Stages::stages`].
    pub stage: usize,
    /// The argument the function reads it by.
    pub binding: &'static str,
}

/// Every stage, its functions, and what each function reads.
#[derive(Clone, Debug, Default)]
pub struct Stages {
    /// The functions that compute the stages.
    pub functions: Vec<Function>,
    /// Every stage, preludes first.
    pub stages: Vec<Stage>,
    /// The stages each function reads, by function name, inner stage first.
    pub reads: HashMap<String, Vec<StageRead>>,
}

/// The binding a function reads a prelude by.
pub const PRELUDE: &str = "pre";
/// The binding a reaction block reads its member's stage by.
pub const MEMBER: &str = "mem";
/// The binding a reaction block and its member stage read the member's motion by.
pub const MOTION: &str = "mot";
/// The binding a function reads its family's states tier by.
pub const STATES: &str = "sts";
/// The binding a global reaction block reads the global stage by.
pub const GLOBAL: &str = "stg";
/// The binding a global reaction block, the global stage and the global generalized
/// forces read the global motion by.
pub const GLOBAL_MOTION: &str = "gmo";

/// What a symbol varies with: whether it differs from member to member, whether
/// it may change between the calls of a group at one instant, and whether it reads
/// an acceleration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Varies {
    member: bool,
    call: bool,
    accel: bool,
}

impl Varies {
    fn join(self, o: Varies) -> Varies {
        Varies {
            member: self.member || o.member,
            call: self.call || o.call,
            accel: self.accel || o.accel,
        }
    }
}

/// How a group's calls at one instant differ, and so what its stages may hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Calls {
    /// Every call at an instant (each friction iterate, each source's share) reads
    /// other reactions: the prelude and the member stage are computed once per
    /// instant and hold nothing that reads them.
    Reactions,
    /// Every call (each iterate of the free coordinates' accelerations) reads other
    /// reactions and other accelerations: the prelude and the member stage are
    /// computed once per instant's positions and velocities and hold nothing that
    /// reads either. (The reaction blocks do not stage so: their accelerations'
    /// terms would cost each of their many solves more than the iterates save.)
    Iterates,
    /// Every call (each of the integrator's iterates) reads other states: the
    /// prelude and the member stage are computed once per instant from what does
    /// not read the states, and the states tier (what the members share that reads
    /// the global states) for each call.
    States,
    /// One call per instant (a Jacobian is assembled once): the prelude may read
    /// the states, and the members share no stage.
    Once,
    /// Entities' functions, called once each per member and instant, all of a
    /// member's together: the stages hold what reads the positions, velocities and
    /// accelerations alone, the member stage only what two or more of them share,
    /// so that each entity's own equations stay in its own function. A load's terms
    /// that read the hydraulics are its own.
    Frame,
}

/// What a symbol of a family's group varies with (global states and runtime values
/// are the same for every member; a family's parameters may differ member by member).
fn family_varies(cx: &Cx, s: &Sym, calls: Calls) -> Varies {
    let plan = cx.plan;
    let member = match s {
        Sym::Param(k) => cx.low.model.params[*k as usize].family.is_some(),
        Sym::Coord { .. } | Sym::Var(_) => false,
        Sym::State(_) | Sym::Extern(_) => !matches!(plan.layout.access(s), Some(("xg" | "ug", _))),
        Sym::Index(_) | Sym::Sum(_) => true,
        Sym::Reaction(_) | Sym::ReactionSum(_) | Sym::Friction(_) | Sym::Source(_) => true,
    };
    let call = match calls {
        Calls::Reactions => matches!(
            s,
            Sym::Reaction(_) | Sym::ReactionSum(_) | Sym::Friction(_) | Sym::Source(_)
        ),
        Calls::Iterates => matches!(
            s,
            Sym::Reaction(_)
                | Sym::ReactionSum(_)
                | Sym::Friction(_)
                | Sym::Source(_)
                | Sym::Coord { order: 2, .. }
        ),
        Calls::States | Calls::Once => matches!(s, Sym::State(_) | Sym::Sum(_)),
        Calls::Frame => !matches!(
            s,
            Sym::Param(_) | Sym::Coord { .. } | Sym::Var(_) | Sym::Index(_)
        ),
    };
    let accel = matches!(s, Sym::Coord { order: 2, .. });
    Varies {
        member,
        call,
        accel,
    }
}

/// Every node's level in a family's group: 0 for what the members share (the
/// prelude), 2 for what a member computes once per instant (its stage), 1 for the
/// part of that which reads no acceleration in the reaction solve (its motion) and,
/// in the rates, for what the members share that reads the global states (the
/// states tier), 3 for what each call computes (in the frame, what reads the
/// hydraulics; the caller moves there what one entity alone computes).
fn family_levels(cx: &Cx, roots: &[NodeId], calls: Calls) -> HashMap<NodeId, u8> {
    let mut level = HashMap::new();
    for (n, v) in varies(cx, roots, calls) {
        let l = match (v.member, v.call, calls) {
            (false, true, Calls::States) => 1,
            // A prelude computed for every call may read what changes between calls.
            (false, true, Calls::Once) => 0,
            (_, true, _) => 3,
            (true, false, Calls::Reactions) if !v.accel => 1,
            (true, false, _) => 2,
            // What reads an acceleration is computed at every iterate of the free
            // coordinates' accelerations: in the member stage, so that the prelude
            // reads none and serves them all (an acceleration times a coefficient
            // the members share, of an affine form).
            (false, false, Calls::Reactions) if v.accel => 2,
            (false, false, _) => 0,
        };
        level.insert(n, l);
    }
    level
}

/// What every node under `roots` varies with: its symbols' joined.
fn varies(cx: &Cx, roots: &[NodeId], calls: Calls) -> Vec<(NodeId, Varies)> {
    let g = &cx.low.g;
    let mut out: HashMap<NodeId, Varies> = HashMap::new();
    let mut order = Vec::new();
    for n in g.topo(roots) {
        let v = match g.node(n) {
            Node::Sym(s) => family_varies(cx, s, calls),
            _ => g
                .children(n)
                .iter()
                .fold(Varies::default(), |v, c| v.join(out[c])),
        };
        out.insert(n, v);
        order.push((n, v));
    }
    order
}

/// Every node's level in the global reaction solve: 0 for what reads no
/// acceleration (the global motion), 2 for the rest of the global stage, 3 for what
/// reads the reactions (the hydraulic sums are fixed during a solve).
fn global_levels(cx: &Cx, roots: &[NodeId]) -> HashMap<NodeId, u8> {
    varies(cx, roots, Calls::Reactions)
        .into_iter()
        .map(|(n, v)| {
            (
                n,
                if v.call {
                    3
                } else if v.accel {
                    2
                } else {
                    0
                },
            )
        })
        .collect()
}

fn atomic(g: &Graph, n: NodeId) -> bool {
    matches!(g.node(n), Node::Const(_) | Node::Sym(_))
}

/// A function that computes its nodes of level `threshold` and above from `roots`:
/// the nodes below it that it reads, by level.
fn reads(
    g: &Graph,
    roots: &[NodeId],
    level: &HashMap<NodeId, u8>,
    threshold: u8,
    out: &mut [BTreeSet<NodeId>],
) {
    let mut seen = std::collections::HashSet::new();
    let mut stack: Vec<NodeId> = Vec::new();
    for &r in roots {
        if level[&r] < threshold {
            if !atomic(g, r) {
                out[level[&r] as usize].insert(r);
            }
        } else {
            stack.push(r);
        }
    }
    while let Some(n) = stack.pop() {
        if !seen.insert(n) {
            continue;
        }
        for c in g.children(n) {
            if level[&c] < threshold {
                if !atomic(g, c) {
                    out[level[&c] as usize].insert(c);
                }
            } else {
                stack.push(c);
            }
        }
    }
}

/// The nodes that two or more of `funcs` compute.
fn shared_by_two(g: &Graph, funcs: &[&Function]) -> std::collections::HashSet<NodeId> {
    let mut count: HashMap<NodeId, usize> = HashMap::new();
    for x in funcs {
        for n in g.topo(&roots_of(x)) {
            *count.entry(n).or_default() += 1;
        }
    }
    count
        .into_iter()
        .filter(|&(_, c)| c >= 2)
        .map(|(n, _)| n)
        .collect()
}

fn roots_of(f: &Function) -> Vec<NodeId> {
    let mut r = Vec::new();
    f.ret.roots(&mut r);
    r
}

/// Sorted by height, then in canonical order: the order the stage computes them.
fn ordered(g: &Graph, set: &BTreeSet<NodeId>) -> Vec<NodeId> {
    let all: Vec<NodeId> = set.iter().copied().collect();
    let height = heights(g, &g.topo(&all));
    let mut v = all;
    v.sort_by(|a, b| height[a].cmp(&height[b]).then_with(|| g.cmp(*a, *b)));
    v
}

/// `snake_case` as `CamelCase`, for the types named after a family or group.
pub fn camel(s: &str) -> String {
    s.split('_')
        .map(|w| {
            let mut c = w.chars();
            match c.next() {
                Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// The functions of family `f` that the runtime calls together, by group name, with
/// how the calls at one instant differ.
fn family_groups<'p>(cx: &Cx<'p>, f: usize) -> Vec<(Group, Calls, Vec<&'p Function>)> {
    let index = &cx.low.model.families[f].index;
    let named = |names: &[String]| -> Vec<&'p Function> {
        cx.functions
            .iter()
            .copied()
            .filter(|x| names.contains(&x.name))
            .collect()
    };
    let reactions: Vec<&Function> = cx
        .functions
        .iter()
        .copied()
        .filter(|x| {
            x.family == Some(f)
                && matches!(x.kind, Kind::Reaction | Kind::Coefficients | Kind::Friction)
        })
        .collect();
    let frame: Vec<&Function> = cx
        .functions
        .iter()
        .copied()
        .filter(|x| x.family == Some(f) && matches!(x.kind, Kind::Body | Kind::Joint | Kind::Load))
        .collect();
    let dynamics: Vec<&Function> = cx
        .functions
        .iter()
        .copied()
        .filter(|x| x.family == Some(f) && x.kind == Kind::Dynamics)
        .collect();
    vec![
        // The initial values are computed once, before any state exists: they
        // share nothing worth a prelude.
        (
            Group::Rates,
            Calls::States,
            named(&[format!("family_{index}_rates")]),
        ),
        // A Jacobian is assembled once per instant: its members need no stage.
        (
            Group::Jacobian,
            Calls::Once,
            named(&[format!("family_{index}_jacobian")]),
        ),
        (Group::Reactions, Calls::Reactions, reactions),
        (Group::Dynamics, Calls::Iterates, dynamics),
        (Group::Frame, Calls::Frame, frame),
    ]
}

/// A family's group, whose stages are named for both: `prelude_i_rates`,
/// `PreludeIRates`.
struct Scope<'s> {
    family: usize,
    index: &'s str,
    /// The index as the emitted code binds it, the holders' field for the family.
    ident: &'s str,
    group: &'static str,
}

impl Scope<'_> {
    /// The stage `prefix` of this family's group, held in `holder`.
    fn stage(
        &self,
        prefix: &str,
        holder: Holder,
        fields: Vec<NodeId>,
        names: Vec<String>,
    ) -> Stage {
        let (index, group) = (self.index, self.group);
        Stage {
            function: format!("{prefix}_{index}_{group}"),
            type_name: format!("{}{}{}", camel(prefix), camel(index), camel(group)),
            holder,
            field: self.ident.to_string(),
            family: Some(self.family),
            fields,
            names,
        }
    }
}

/// What the stages are found from: the graph, the plan and every function.
struct Cx<'a> {
    low: &'a Lowerer<'a>,
    plan: &'a Plan,
    functions: Vec<&'a Function>,
}

impl<'a> Cx<'a> {
    fn new(
        low: &'a Lowerer<'a>,
        plan: &'a Plan,
        reactions: &'a Reactions,
        dynamics: &'a Dynamics,
    ) -> Cx<'a> {
        Cx {
            low,
            plan,
            functions: functions_before(plan, reactions, dynamics).collect(),
        }
    }
}

/// Every function the passes before the stages made, in their order: the plan's,
/// the reaction solve's, the dynamics'.
pub fn functions_before<'a>(
    plan: &'a Plan,
    reactions: &'a Reactions,
    dynamics: &'a Dynamics,
) -> impl Iterator<Item = &'a Function> {
    plan.functions
        .iter()
        .chain(&reactions.functions)
        .chain(&dynamics.functions)
}

/// The affine forms in the accelerations of the fields of the reaction solve's
/// member stages and global stage ([`Graph::affine_in`]), by field: what [`build`]
/// computes those fields as. Found before the stages, since the forms are new
/// nodes of the graph.
pub fn affine_forms(
    low: &mut Lowerer,
    plan: &Plan,
    reactions: &Reactions,
    dynamics: &Dynamics,
) -> BTreeMap<NodeId, NodeId> {
    let fields: BTreeSet<NodeId> = {
        let cx = Cx::new(low, plan, reactions, dynamics);
        let mut by_level = vec![BTreeSet::new(); 4];
        for f in 0..low.model.families.len() {
            for (kind, calls, funcs) in family_groups(&cx, f) {
                if kind != Group::Reactions {
                    continue;
                }
                let all: Vec<NodeId> = funcs.iter().flat_map(|x| roots_of(x)).collect();
                let level = family_levels(&cx, &all, calls);
                for x in &funcs {
                    reads(&low.g, &roots_of(x), &level, 3, &mut by_level);
                }
            }
        }
        let globals = global_functions(&cx, reactions);
        let all: Vec<NodeId> = globals.iter().flat_map(|x| roots_of(x)).collect();
        let level = global_levels(&cx, &all);
        for x in &globals {
            reads(&low.g, &roots_of(x), &level, 3, &mut by_level);
        }
        std::mem::take(&mut by_level[2])
    };
    let accelerations: Vec<Sym> = (0..low.model.coords.len())
        .map(|k| Sym::Coord {
            coord: k as u32,
            order: 2,
        })
        .collect();
    fields
        .into_iter()
        .filter_map(|n| low.g.affine_in(n, &accelerations).map(|form| (n, form)))
        .collect()
}

/// Finds the stages of the functions the earlier passes made: the last pass
/// before emission.
pub fn build(
    low: &Lowerer,
    plan: &Plan,
    reactions: &Reactions,
    dynamics: &Dynamics,
    forms: &BTreeMap<NodeId, NodeId>,
) -> Stages {
    let cx = Cx::new(low, plan, reactions, dynamics);
    // The node a stage's field is computed as: its affine form where it has one.
    let computed = |fields: &[NodeId]| -> Vec<NodeId> {
        fields
            .iter()
            .map(|n| forms.get(n).copied().unwrap_or(*n))
            .collect()
    };
    let mut stages = Stages::default();
    let mut new_functions = Vec::new();
    for f in 0..low.model.families.len() {
        let index = low.model.families[f].index.clone();
        let ident = crate::naming::index_ident(low.model, f);
        // The reaction solve's motion, once found: the generalized forces read it too.
        let mut reactions_motion = None;
        for (kind, calls, funcs) in family_groups(&cx, f) {
            let group = kind.name();
            if funcs.is_empty() {
                continue;
            }
            let mut all: Vec<NodeId> = funcs.iter().flat_map(|x| roots_of(x)).collect();
            // The affine forms the member stage computes its fields as are levelled
            // with the functions' nodes.
            if calls == Calls::Reactions {
                all = with_forms(&low.g, all, forms);
            }
            let mut level = family_levels(&cx, &all, calls);
            // A member's kinematic node that one entity alone computes stays in that
            // entity's function: an edit of the entity changes its own function.
            if calls == Calls::Frame {
                let shared = shared_by_two(&low.g, &funcs);
                for (n, l) in level.iter_mut() {
                    if *l == 2 && !shared.contains(n) {
                        *l = 3;
                    }
                }
            }
            // The generalized forces and the reaction solve are evaluated at the same
            // positions and velocities, the motion first: what the motion holds, the
            // forces read from it (level 1) instead of computing the member's
            // kinematics again. So does a sample's frame for its checks, after the
            // sample's solve (a frame of its own computes the motion first).
            let shared_motion =
                reactions_motion.filter(|_| matches!(kind, Group::Dynamics | Group::Frame));
            if let Some(k) = shared_motion {
                let motion: &Stage = &stages.stages[k];
                for n in &motion.fields {
                    if let Some(l) = level.get_mut(n) {
                        *l = 1;
                    }
                }
            }
            let g = &low.g;
            let mut by_level = vec![BTreeSet::new(); 4];
            // The functions that read a member stage: the reaction blocks, sums and
            // friction, called for every solve at an instant, the rates, called for
            // every iterate of the integrator, the generalized forces, for every
            // iterate of the accelerations, and the bodies, joints and loads, all of
            // a member's at once. A Jacobian is assembled once per instant.
            let staged = calls != Calls::Once;
            let threshold = if staged { 3 } else { 1 };
            for x in &funcs {
                reads(g, &roots_of(x), &level, threshold, &mut by_level);
            }
            // Each stage computes its fields from the stages below it: the member
            // stage from the motion and the prelude, the motion (or the rates'
            // states tier, which no member stage reads) from the prelude.
            let member: Vec<NodeId> = ordered(g, &by_level[2]);
            // Only the reaction solve's member stage computes affine forms (the
            // others' levels do not hold them).
            let computed = |fields: &[NodeId]| match calls {
                Calls::Reactions => computed(fields),
                _ => fields.to_vec(),
            };
            let member_computed = computed(&member);
            reads(g, &member_computed, &level, 2, &mut by_level);
            // A shared motion's fields are the reaction solve's: what they read is
            // computed there.
            let motion: Vec<NodeId> = ordered(g, &by_level[1]);
            if shared_motion.is_none() {
                reads(g, &motion, &level, 1, &mut by_level);
            }
            let (motion, states) = match calls {
                Calls::States => (Vec::new(), motion),
                _ => (motion, Vec::new()),
            };
            let prelude: Vec<NodeId> = ordered(g, &by_level[0]);
            if prelude.is_empty() && motion.is_empty() && member.is_empty() && states.is_empty() {
                continue;
            }
            let scope = Scope {
                family: f,
                index: &index,
                ident: &ident,
                group,
            };
            let pre_stage = stages.stages.len();
            let pre_names = field_names(&cx, &prelude, &[]);
            stages
                .stages
                .push(scope.stage("prelude", Holder::Prelude(kind), prelude, pre_names));
            new_functions.push(stage_function(
                &cx,
                &stages.stages[pre_stage],
                &stages.stages[pre_stage].fields,
                Signature::Prelude(f),
                format!(
                    "What the members' {group} share at one instant: computed once, read by every member"
                ),
            ));
            // What each member-level function reads, inner stage first.
            let mut inner = vec![StageRead {
                stage: pre_stage,
                binding: PRELUDE,
            }];
            if staged {
                let tiers = [
                    (motion, Holder::Motion(kind), "motion", MOTION),
                    (member, Holder::Member(kind), "member", MEMBER),
                ];
                for (fields, holder, prefix, binding) in tiers {
                    if let (Some(k), Holder::Motion(_)) = (shared_motion, holder) {
                        if !fields.is_empty() {
                            inner.push(StageRead { stage: k, binding });
                        }
                        continue;
                    }
                    if fields.is_empty() {
                        continue;
                    }
                    let k = stages.stages.len();
                    let given: Vec<(&Stage, &str)> = inner
                        .iter()
                        .map(|r| (&stages.stages[r.stage], r.binding))
                        .collect();
                    let names = field_names(&cx, &fields, &given);
                    let computed = computed(&fields);
                    stages
                        .stages
                        .push(scope.stage(prefix, holder, fields, names));
                    new_functions.push(stage_function(
                        &cx,
                        &stages.stages[k],
                        &computed,
                        Signature::Member(f),
                        match (holder, calls) {
                            (Holder::Motion(_), _) => "What one member's reaction blocks, sums and friction share that reads no acceleration: computed once per member and positions and velocities, read by every solve and every iterate of the accelerations".into(),
                            (_, Calls::Reactions) => "What one member's reaction blocks, sums and friction share: computed once per member and instant, read by every solve".into(),
                            (_, Calls::States | Calls::Once) => format!("What one member's {group} compute before they read its states: computed once per member and instant, read by every iterate"),
                            (_, Calls::Iterates) => format!("What one member's {group} compute before they read its reactions and accelerations: computed once per member and instant, read by every iterate of the accelerations"),
                            (_, Calls::Frame) => "What two or more of one member's bodies' motions, joints' geometry and loads share: computed once per member and instant, read by each of them".into(),
                        },
                    ));
                    stages
                        .reads
                        .insert(stages.stages[k].function.clone(), inner.clone());
                    if let Holder::Motion(Group::Reactions) = holder {
                        reactions_motion = Some(k);
                    }
                    inner.push(StageRead { stage: k, binding });
                }
                // The rates' states tier reads the prelude alone, and only the
                // members' calls read it.
                if !states.is_empty() {
                    let k = stages.stages.len();
                    let names = field_names(&cx, &states, &[(&stages.stages[pre_stage], PRELUDE)]);
                    stages
                        .stages
                        .push(scope.stage("states", Holder::States(kind), states, names));
                    new_functions.push(stage_function(
                        &cx,
                        &stages.stages[k],
                        &stages.stages[k].fields,
                        Signature::Prelude(f),
                        format!("What the members' {group} share that reads the global states: computed at every call, before the members' calls read it"),
                    ));
                    stages
                        .reads
                        .insert(stages.stages[k].function.clone(), vec![inner[0]]);
                    inner.push(StageRead {
                        stage: k,
                        binding: STATES,
                    });
                }
            }
            for x in &funcs {
                let read = reads_of(x, &inner, &stages, &level, 1);
                stages.reads.insert(x.name.clone(), read);
            }
        }
    }
    // The global reaction blocks and friction share the global bodies' kinematics.
    let globals = global_functions(&cx, reactions);
    if !globals.is_empty() {
        // The affine forms the global stage computes its fields as are levelled
        // with the blocks' nodes.
        let all: Vec<NodeId> = globals.iter().flat_map(|x| roots_of(x)).collect();
        let all = with_forms(&low.g, all, forms);
        let level = global_levels(&cx, &all);
        let g = &low.g;
        let mut by_level = vec![BTreeSet::new(); 4];
        for x in &globals {
            reads(g, &roots_of(x), &level, 3, &mut by_level);
        }
        // The stage computes its fields from the motion.
        let stage = ordered(g, &by_level[2]);
        reads(g, &computed(&stage), &level, 2, &mut by_level);
        let motion = ordered(g, &by_level[0]);
        let tiers = [
            (
                motion,
                Holder::GlobalMotion,
                "motion_global_reactions",
                GLOBAL_MOTION,
                "What the global reaction blocks share that reads no acceleration: computed once per positions and velocities, read by the global stage, every block of every solve and the global generalized forces",
            ),
            (
                stage,
                Holder::Global,
                "stage_global_reactions",
                GLOBAL,
                "What the global reaction blocks share: computed once per instant, read by every block of every solve",
            ),
        ];
        let mut inner: Vec<StageRead> = Vec::new();
        for (fields, holder, function, binding, doc) in tiers {
            if fields.is_empty() {
                continue;
            }
            let k = stages.stages.len();
            let given: Vec<(&Stage, &str)> = inner
                .iter()
                .map(|r| (&stages.stages[r.stage], r.binding))
                .collect();
            let names = field_names(&cx, &fields, &given);
            let computed = computed(&fields);
            stages.stages.push(Stage {
                function: function.into(),
                type_name: camel(function),
                holder,
                field: "reactions".into(),
                family: None,
                fields,
                names,
            });
            new_functions.push(stage_function(
                &cx,
                &stages.stages[k],
                &computed,
                Signature::GlobalStage,
                doc.into(),
            ));
            stages.reads.insert(function.into(), inner.clone());
            inner.push(StageRead { stage: k, binding });
        }
        for x in &globals {
            let read = reads_of(x, &inner, &stages, &level, 0);
            stages.reads.insert(x.name.clone(), read);
        }
        // The global generalized forces are evaluated at the motion's positions
        // and velocities: what it holds they read rather than compute again.
        if let Some(motion) = inner.iter().find(|r| r.binding == GLOBAL_MOTION) {
            for x in cx
                .functions
                .iter()
                .filter(|x| x.kind == Kind::Dynamics && matches!(x.signature, Signature::Global))
            {
                stages.reads.insert(x.name.clone(), vec![*motion]);
            }
        }
    }
    stages.functions = new_functions;
    stages
}

/// `roots` and the affine forms of the nodes under them.
fn with_forms(g: &Graph, mut roots: Vec<NodeId>, forms: &BTreeMap<NodeId, NodeId>) -> Vec<NodeId> {
    let under: std::collections::HashSet<NodeId> = g.topo(&roots).into_iter().collect();
    roots.extend(
        forms
            .iter()
            .filter(|(n, _)| under.contains(n))
            .map(|(_, form)| *form),
    );
    roots
}

/// The global reaction blocks and friction.
fn global_functions<'a>(cx: &Cx<'a>, reactions: &Reactions) -> Vec<&'a Function> {
    let block_functions: BTreeSet<String> = reactions
        .scopes
        .iter()
        .flat_map(|s| {
            s.blocks
                .iter()
                .flat_map(|b| [b.coefficients.clone(), b.rhs.clone()])
        })
        .collect();
    cx.functions
        .iter()
        .copied()
        .filter(|x| {
            x.family.is_none() && (block_functions.contains(&x.name) || x.kind == Kind::Friction)
        })
        .collect()
}

/// The stages function `x` reads, of `inner`: all of them, except for a block's
/// coefficients, which are computed with the motion (level at most `motion`), before
/// the stages above it: they read the prelude and the motion alone.
fn reads_of(
    x: &Function,
    inner: &[StageRead],
    stages: &Stages,
    level: &HashMap<NodeId, u8>,
    motion: u8,
) -> Vec<StageRead> {
    if x.kind != Kind::Coefficients {
        return inner.to_vec();
    }
    // The coefficients of a reaction are the joints' geometry: the equations are
    // linear in the reactions, and accelerations, friction and source weights
    // enter the right-hand sides alone.
    for n in roots_of(x) {
        assert!(
            level.get(&n).is_none_or(|&l| l <= motion),
            "a coefficient of `{}` varies between the solves at one position",
            x.name
        );
    }
    inner
        .iter()
        .copied()
        .filter(|r| {
            matches!(
                stages.stages[r.stage].holder,
                Holder::Prelude(_) | Holder::Motion(_) | Holder::GlobalMotion
            )
        })
        .collect()
}

/// The function that computes a stage: its fields, as a struct, each as the node
/// `computed` holds for it (itself, or its affine form). Field names are given by
/// the emitter's schedule of this function.
fn stage_function(
    cx: &Cx,
    stage: &Stage,
    computed: &[NodeId],
    signature: Signature,
    doc: String,
) -> Function {
    let span = match stage.family {
        Some(f) => cx.low.model.families[f].span,
        None => cx
            .functions
            .iter()
            .find(|x| x.kind == Kind::Reaction && x.family.is_none())
            .map_or(model_dsl::Span::default(), |x| x.span),
    };
    Function {
        kind: Kind::Stage,
        entity: stage.function.clone(),
        name: stage.function.clone(),
        family: stage.family,
        signature,
        span,
        doc: Some(doc),
        ret: Ret::Struct(
            stage.type_name.clone(),
            stage
                .names
                .iter()
                .zip(computed)
                .map(|(name, n)| (name.clone(), Ret::Scalar(*n)))
                .collect(),
        ),
    }
}

/// Names for a stage's fields, in order; the inner stages' fields are read by their
/// bindings.
fn field_names(cx: &Cx, fields: &[NodeId], inner: &[(&Stage, &str)]) -> Vec<String> {
    let model = model_names(cx.low);
    let mut namer = Namer::new(&cx.low.g, &model, &BTreeSet::new());
    for (stage, binding) in inner {
        for (n, name) in stage.fields.iter().zip(&stage.names) {
            namer.given(*n, format!("{binding}.{name}"));
        }
    }
    fields.iter().map(|n| namer.name(*n)).collect()
}

impl Stages {
    /// The nodes function `name` reads from stages, with the text it reads them by
    /// (`pre.cos_theta`).
    pub fn given(&self, name: &str) -> HashMap<NodeId, String> {
        let mut out = HashMap::new();
        for r in self.reads.get(name).into_iter().flatten() {
            let s = &self.stages[r.stage];
            for (n, field) in s.fields.iter().zip(&s.names) {
                out.insert(*n, format!("{}.{field}", r.binding));
            }
        }
        out
    }
}
